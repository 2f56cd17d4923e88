// SPDX-License-Identifier: MIT
#include "hapticon/core/teleop/link_model.hpp"

#include <cmath>
#include <sstream>

namespace hapticon::core::teleop {

namespace {

std::uint64_t splitMix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

void checkRange(const std::string& where, const char* field, double v, double lo, double hi,
                bool hi_open, const char* unit) {
  const bool ok = std::isfinite(v) && v >= lo && (hi_open ? v < hi : v <= hi);
  if (ok) return;
  std::ostringstream msg;
  msg << where << ": " << field << ": expected a number from " << lo << " to " << hi
      << (hi_open ? " (excluded)" : "") << unit << ", got " << v;
  throw LinkParamsError(msg.str());
}

}  // namespace

void validate(const LinkParams& p, const std::string& where) {
  checkRange(where, "delay", p.delay, 0.0, kMaxLinkDelay, false, " [s]");
  checkRange(where, "jitter", p.jitter, 0.0, p.delay, false, " [s] (at most the delay)");
  checkRange(where, "loss", p.loss, 0.0, 1.0, true, "");
  checkRange(where, "duplicate", p.duplicate, 0.0, 1.0, false, "");
  checkRange(where, "duplicate_lag", p.duplicate_lag, 0.0, 0.1, false, " [s]");
  checkRange(where, "reorder", p.reorder, 0.0, 1.0, false, "");
  checkRange(where, "reorder_extra", p.reorder_extra, 0.0, 0.1, false, " [s]");
}

LinkRandom::LinkRandom(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (std::uint64_t& w : s_)
    w = splitMix(x);
}

std::uint64_t LinkRandom::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double LinkRandom::uniform() {
  return static_cast<double>(next() >> 11) * 0x1.0p-53;
}

LinkDirection::LinkDirection(const LinkParams& params, std::uint64_t seed)
    : params_(params), random_(seed) {
  validate(params, "link");
}

LinkFate LinkDirection::fate(double t_send) {
  ++sent_;
  // Every draw is made whatever the outcome, so that one parameter does not shift the random
  // sequence of the others (a run with loss sees the same jitter as one without).
  const double u_loss = random_.uniform();
  const double u_jitter = random_.uniform();
  const double u_reorder = random_.uniform();
  const double u_extra = random_.uniform();
  const double u_dup = random_.uniform();
  const double u_lag = random_.uniform();
  LinkFate f;
  if (u_loss < params_.loss) {
    ++lost_;
    return f;
  }
  const double delay = std::max(0.0, params_.delay + params_.jitter * (2.0 * u_jitter - 1.0));
  double arrival = t_send + delay;
  if (u_reorder < params_.reorder) {
    ++reordered_;
    arrival += params_.reorder_extra * u_extra;  // out of the queue: may be overtaken
  } else {
    arrival = std::max(arrival, queue_tail_);
    queue_tail_ = arrival;
  }
  f.deliveries = 1;
  f.arrival[0] = arrival;
  if (u_dup < params_.duplicate) {
    ++duplicated_;
    f.deliveries = 2;
    f.arrival[1] = arrival + params_.duplicate_lag * u_lag;
  }
  return f;
}

}  // namespace hapticon::core::teleop
