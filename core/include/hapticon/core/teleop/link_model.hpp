// SPDX-License-Identifier: MIT
#pragma once
// The network between a teleoperation master and its remote robot, as a seeded model of one
// direction of a link (docs/teleoperation.md, "The link model"). A packet sent at t_send is
// lost, delivered once or delivered twice, each delivery at its own arrival time:
//   - delay: a one-way delay `delay` [s] plus a jitter drawn uniformly in [-jitter, +jitter] [s]
//     (clamped at 0);
//   - order: a link is a queue, so a packet never overtakes the one sent before it (its arrival
//     is at least the previous delivery's): jitter varies the delay without reordering;
//   - reorder: with probability `reorder` a packet leaves the queue instead and is held an extra
//     uniform [0, reorder_extra] [s], so later packets may overtake it;
//   - loss: probability `loss` per packet, independent;
//   - duplicate: with probability `duplicate` a delivered packet comes a second time, up to
//     `duplicate_lag` [s] after its first delivery.
// Everything comes from one seed (SplitMix64 streams, xoshiro256** draws), so a run is exactly
// reproducible. The same model drives the simulated bench (DelayLine, simulated time) and the
// UDP relay (hapticon-cli link-relay, CLOCK_MONOTONIC).
//
// Threads: plain objects, owned by one thread; fate() allocates nothing.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace hapticon::core::teleop {

inline constexpr double kMaxLinkDelay = 0.5;  // one-way [s] (the 0–500 ms)

struct LinkParams {
  double delay = 0.0;           // one-way [s], [0, kMaxLinkDelay]
  double jitter = 0.0;          // ± [s], [0, delay] (a jittered delay is never negative)
  double loss = 0.0;            // probability per packet, [0, 1)
  double duplicate = 0.0;       // probability per delivered packet, [0, 1]
  double duplicate_lag = 1e-3;  // [s], [0, 0.1]
  double reorder = 0.0;         // probability per packet, [0, 1]
  double reorder_extra = 5e-3;  // [s], [0, 0.1]
};

// Refused parameters: what() names the field, its value and the range.
class LinkParamsError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
// Throws LinkParamsError; `where` prefixes the message ("forward", "--forward-delay", ...).
void validate(const LinkParams& p, const std::string& where);

// xoshiro256** seeded by SplitMix64: the same numbers on every platform (std distributions are
// not specified bit for bit).
class LinkRandom {
 public:
  explicit LinkRandom(std::uint64_t seed);
  std::uint64_t next();
  double uniform();  // [0, 1)

 private:
  std::array<std::uint64_t, 4> s_{};
};

// What happened to one packet: 0, 1 or 2 deliveries, in arrival order.
struct LinkFate {
  int deliveries = 0;
  std::array<double, 2> arrival{};  // [s], on the sender's clock
};

// One direction of a link.
class LinkDirection {
 public:
  // Throws LinkParamsError for bad parameters.
  LinkDirection(const LinkParams& params, std::uint64_t seed);

  // The fate of a packet sent at t_send [s]; sends must come in non-decreasing time.
  LinkFate fate(double t_send);

  const LinkParams& params() const { return params_; }
  std::uint64_t sent() const { return sent_; }
  std::uint64_t lost() const { return lost_; }
  std::uint64_t duplicated() const { return duplicated_; }
  std::uint64_t reordered() const { return reordered_; }

 private:
  LinkParams params_;
  LinkRandom random_;
  double queue_tail_ = 0.0;  // the last in-order arrival [s]
  std::uint64_t sent_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t duplicated_ = 0;
  std::uint64_t reordered_ = 0;
};

// Packets of type T in flight through a LinkDirection, in simulated time: push() what is sent,
// pop() what has arrived by now, in arrival order (ties in the order sent). The capacity bounds
// the packets in flight; a packet beyond it is dropped and counted (`overflow`).
template <typename T>
class DelayLine {
 public:
  DelayLine(const LinkParams& params, std::uint64_t seed, std::size_t capacity = 8192)
      : link_(params, seed), capacity_(capacity) {
    flight_.reserve(capacity);
  }

  void push(double t_send, const T& packet) {
    const LinkFate f = link_.fate(t_send);
    for (int i = 0; i < f.deliveries; ++i) {
      if (flight_.size() >= capacity_) {
        ++overflow_;
        continue;
      }
      flight_.push_back({f.arrival[i], order_++, packet});
      std::push_heap(flight_.begin(), flight_.end(), later);
    }
  }

  // The next packet that has arrived by `now` [s]; false when none.
  bool pop(double now, T& out) {
    if (flight_.empty() || flight_.front().arrival > now) return false;
    std::pop_heap(flight_.begin(), flight_.end(), later);
    out = flight_.back().packet;
    flight_.pop_back();
    return true;
  }

  const LinkDirection& link() const { return link_; }
  std::size_t inFlight() const { return flight_.size(); }
  std::uint64_t overflow() const { return overflow_; }

 private:
  struct InFlight {
    double arrival;
    std::uint64_t order;
    T packet;
  };
  static bool later(const InFlight& a, const InFlight& b) {
    return a.arrival != b.arrival ? a.arrival > b.arrival : a.order > b.order;
  }

  LinkDirection link_;
  std::size_t capacity_;
  std::vector<InFlight> flight_;  // a min-heap on (arrival, order)
  std::uint64_t order_ = 0;
  std::uint64_t overflow_ = 0;
};

}  // namespace hapticon::core::teleop
