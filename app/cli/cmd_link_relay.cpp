// SPDX-License-Identifier: MIT
// hapticon-cli link-relay: a user-space UDP relay on the loopback interface that puts the link
// model of core/teleop/link_model.hpp (delay, jitter, loss, duplication, reordering) between a
// teleoperation master and its robot, one direction for the state stream and one for the
// commands, each seeded, for --duration seconds. It prints {"forward": {...}, "backward": {...},
// "duration_s"} (docs/teleoperation.md, "The link relay").
//
// One thread: poll() on the listening sockets, datagrams held in a fixed pool (no allocation while
// relaying) until their arrival time on CLOCK_MONOTONIC, then sent on. Datagrams still held when
// the relay ends are counted as `in_flight_at_end`.

#include <poll.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/teleop/link_model.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "hapticon/stream/udp_socket.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

namespace tp = core::teleop;

constexpr std::size_t kMaxDatagram = 4096;  // the state and command receivers' own bound
constexpr std::size_t kPoolSize = 8192;     // datagrams in flight per direction

struct DirectionOptions {
  std::string in, out;  // HOST:PORT
  double delay_ms = 0.0, jitter_ms = 0.0, loss = 0.0, duplicate = 0.0, reorder = 0.0;
};

struct RelayOptions {
  DirectionOptions forward, backward;
  double duration_s = 10.0;
  std::uint64_t seed = 1;
};

stream::Endpoint loopbackEndpoint(const std::string& host_port, const std::string& option) {
  try {
    return stream::parseEndpoint("bin:" + host_port, false);
  } catch (const stream::EndpointError& e) {
    const std::string why = e.what();
    if (why.find("not a loopback address") != std::string::npos) {
      throw CliError(option + ": '" + host_port +
                     "' is not on 127.0.0.0/8; the relay stays on the loopback interface");
    }
    throw CliError(option + ": " + why + " (expected HOST:PORT on 127.0.0.0/8)");
  }
}

tp::LinkParams linkParams(const DirectionOptions& d, const std::string& name) {
  tp::LinkParams p;
  p.delay = 1e-3 * d.delay_ms;
  p.jitter = 1e-3 * d.jitter_ms;
  p.loss = d.loss;
  p.duplicate = d.duplicate;
  p.reorder = d.reorder;
  try {
    tp::validate(p, "--" + name);
  } catch (const tp::LinkParamsError& e) {
    throw CliError(e.what());
  }
  return p;
}

// One direction: a listening socket, a sender, the link's fates, the datagrams in flight.
class RelayDirection {
 public:
  RelayDirection(const DirectionOptions& o, const std::string& name, std::uint64_t seed)
      : name_(name),
        in_spec_(o.in),
        out_spec_(o.out),
        link_(linkParams(o, name), seed),
        pool_(kPoolSize) {
    const stream::Endpoint in = loopbackEndpoint(o.in, "--" + name + "-in");
    const stream::Endpoint out = loopbackEndpoint(o.out, "--" + name + "-out");
    try {
      rx_ = stream::UdpSocket::receiver(in, 1 << 20);
      tx_ = stream::UdpSocket::sender(out);
    } catch (const stream::SocketError& e) {
      throw std::runtime_error("--" + name + ": " + e.what());
    }
    free_.reserve(kPoolSize);
    for (std::size_t i = 0; i < kPoolSize; ++i)
      free_.push_back(kPoolSize - 1 - i);
    heap_.reserve(kPoolSize);
  }

  int fd() const { return rx_.fd(); }

  // Takes every datagram waiting on the socket.
  void receive(double now) {
    std::array<std::uint8_t, kMaxDatagram> buf{};
    for (;;) {
      const long n = rx_.receive(buf, 0.0);
      if (n < 0) return;
      ++received_;
      if (static_cast<std::size_t>(n) > buf.size()) {
        ++oversized_;
        continue;
      }
      const tp::LinkFate f = link_.fate(now);
      for (int i = 0; i < f.deliveries; ++i)
        hold(buf.data(), static_cast<std::size_t>(n), f.arrival[i]);
    }
  }

  // Sends what is due; returns the next arrival time (infinity when none is held).
  double sendDue(double now) {
    while (!heap_.empty() && heap_.front().arrival <= now) {
      std::pop_heap(heap_.begin(), heap_.end(), later);
      const Held h = heap_.back();
      heap_.pop_back();
      const Slot& s = pool_[h.slot];
      (tx_.send(std::span<const std::uint8_t>(s.bytes.data(), s.size)) == 0 ? forwarded_
                                                                            : send_failed_) += 1;
      free_.push_back(h.slot);
    }
    return heap_.empty() ? INFINITY : heap_.front().arrival;
  }

  nlohmann::json report() const {
    const tp::LinkParams& p = link_.params();
    return {{"in", in_spec_},
            {"out", out_spec_},
            {"delay_ms", 1e3 * p.delay},
            {"jitter_ms", 1e3 * p.jitter},
            {"loss", p.loss},
            {"duplicate", p.duplicate},
            {"reorder", p.reorder},
            {"received", received_},
            {"forwarded", forwarded_},
            {"lost", link_.lost()},
            {"duplicated", link_.duplicated()},
            {"reordered", link_.reordered()},
            {"oversized", oversized_},
            {"overflow", overflow_},
            {"send_failed", send_failed_},
            {"in_flight_at_end", heap_.size()}};
  }

 private:
  struct Slot {
    std::array<std::uint8_t, kMaxDatagram> bytes{};
    std::size_t size = 0;
  };
  struct Held {
    double arrival;
    std::uint64_t order;
    std::size_t slot;
  };
  static bool later(const Held& a, const Held& b) {
    return a.arrival != b.arrival ? a.arrival > b.arrival : a.order > b.order;
  }

  void hold(const std::uint8_t* data, std::size_t n, double arrival) {
    if (free_.empty()) {
      ++overflow_;
      return;
    }
    const std::size_t slot = free_.back();
    free_.pop_back();
    std::memcpy(pool_[slot].bytes.data(), data, n);
    pool_[slot].size = n;
    heap_.push_back({arrival, order_++, slot});
    std::push_heap(heap_.begin(), heap_.end(), later);
  }

  std::string name_, in_spec_, out_spec_;
  tp::LinkDirection link_;
  stream::UdpSocket rx_, tx_;
  std::vector<Slot> pool_;
  std::vector<std::size_t> free_;
  std::vector<Held> heap_;
  std::uint64_t order_ = 0;
  std::uint64_t received_ = 0, forwarded_ = 0, oversized_ = 0, overflow_ = 0, send_failed_ = 0;
};

void linkRelay(CliContext& ctx, const RelayOptions& o) {
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0.0 && o.duration_s <= 3600.0)) {
    throw CliError("--duration: expected a number of seconds in (0, 3600], got " +
                   std::to_string(o.duration_s));
  }
  std::vector<std::unique_ptr<RelayDirection>> dirs;
  dirs.push_back(std::make_unique<RelayDirection>(o.forward, "forward", o.seed * 2 + 1));
  if (!o.backward.in.empty() || !o.backward.out.empty())
    dirs.push_back(std::make_unique<RelayDirection>(o.backward, "backward", o.seed * 2 + 2));
  std::vector<pollfd> fds;
  for (const auto& d : dirs)
    fds.push_back({d->fd(), POLLIN, 0});
  const double start = stream::monotonicSeconds();
  const double end = start + o.duration_s;
  for (;;) {
    const double now = stream::monotonicSeconds();
    if (now >= end) break;
    double next = end;
    for (const auto& d : dirs)
      next = std::min(next, d->sendDue(now));
    const int wait_ms = static_cast<int>(std::clamp(std::ceil((next - now) * 1e3), 0.0, 50.0));
    if (::poll(fds.data(), fds.size(), wait_ms) <= 0) continue;
    const double t = stream::monotonicSeconds();
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      if (fds[i].revents & POLLIN) dirs[i]->receive(t);
    }
  }
  nlohmann::json doc;
  doc["seed"] = o.seed;
  doc["duration_s"] = stream::monotonicSeconds() - start;
  doc["forward"] = dirs[0]->report();
  doc["backward"] = dirs.size() > 1 ? dirs[1]->report() : nlohmann::json(nullptr);
  ctx.print(doc);
}

void addDirection(CLI::App* sub, DirectionOptions& d, const std::string& name,
                  const std::string& what) {
  sub->add_option("--" + name + "-in", d.in, "HOST:PORT the relay listens on for " + what);
  sub->add_option("--" + name + "-out", d.out, "HOST:PORT it sends " + what + " on to");
  sub->add_option("--" + name + "-delay", d.delay_ms, "One-way delay [ms], 0 to 500")
      ->check(finiteIn(0.0, 1e3 * tp::kMaxLinkDelay));
  sub->add_option("--" + name + "-jitter", d.jitter_ms, "± jitter [ms], at most the delay")
      ->check(finiteIn(0.0, 1e3 * tp::kMaxLinkDelay));
  sub->add_option("--" + name + "-loss", d.loss, "Loss probability per datagram [0, 1)")
      ->check(finiteIn(0.0, 0.99));
  sub->add_option("--" + name + "-duplicate", d.duplicate, "Duplication probability")
      ->check(finiteIn(0.0, 1.0));
  sub->add_option("--" + name + "-reorder", d.reorder, "Reordering probability (0-5 ms late)")
      ->check(finiteIn(0.0, 1.0));
}

}  // namespace

void registerLinkRelayCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<RelayOptions>();
  CLI::App* sub = app.add_subcommand(
      "link-relay",
      "A UDP relay on 127.0.0.1 with a seeded delay, jitter, loss, duplication and reordering "
      "per direction (forward: the master's state to the robot; backward: the robot's commands "
      "to the master), for --duration seconds (docs/teleoperation.md)");
  addDirection(sub, o->forward, "forward", "the state stream");
  addDirection(sub, o->backward, "backward", "the commands");
  sub->get_option("--forward-in")->required();
  sub->get_option("--forward-out")->required();
  sub->add_option("--duration", o->duration_s, "Relay for this long [s] (10; at most 3600)")
      ->check(positiveUpTo(3600.0));
  sub->add_option("--seed", o->seed, "Seed of both directions' draws")->check(seedValue());
  sub->callback([&ctx, o] {
    ctx.action = [&ctx, o] {
      if (o->backward.in.empty() != o->backward.out.empty())
        throw CliError("--backward-in and --backward-out: give both or neither");
      linkRelay(ctx, *o);
    };
  });
}

}  // namespace hapticon::cli
