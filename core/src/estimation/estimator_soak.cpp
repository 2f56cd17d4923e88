// SPDX-License-Identifier: MIT
// The soak run (estimation/estimator_soak.hpp): a seeded generator of bounded random motion cut
// into segments, each with one kind of adversarial input, fed to an estimator step by step.

#include "hapticon/core/estimation/estimator_soak.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hapticon::core {
namespace {

// SplitMix64: small, fast and the same on every platform (std distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double symmetric() { return 2.0 * uniform() - 1.0; }           // [-1, 1)
  int below(int n) { return int(uniform() * n); }
  bool chance(double p) { return uniform() < p; }
  double normal() {  // Irwin-Hall: sum of 12 uniforms, mean 0, variance 1
    double s = -6.0;
    for (int i = 0; i < 12; ++i)
      s += uniform();
    return s;
  }

 private:
  std::uint64_t s_;
};

enum class Mode {
  Smooth,        // bounded random motion, torques within the limits
  Jumps,         // single-sample encoder jumps of up to 2 rad, and lasting offsets
  Stuck,         // the reading frozen while the torque goes on
  NanSamples,    // NaN and infinite positions and torques
  TorqueLimits,  // bang-bang torque at the limits
  TorqueBeyond,  // torque 1 to 100 times the limits, now and then 1e6 N·m
  Repeats,       // bursts of repeated samples, irregular time stamps
  StepInQ,       // the pose jumps to another one inside the range and stays
  OutOfRange,    // readings up to 20 rad outside the joint range
  Count,
};

double cpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
}

bool outputFinite(const EstimatorOutput& o) {
  return o.q.allFinite() && o.qd.allFinite() && o.qdd.allFinite() &&
         (!o.has_tau_ext || o.tau_ext.allFinite());
}

}  // namespace

SoakResult runSoak(Estimator& estimator, const DeviceModel& model, const SoakOptions& options) {
  SoakResult r;
  Rng rng(options.seed);
  const double dt = 1.0 / options.rate_hz;
  const Vec7 lo = model.limits.lower, hi = model.limits.upper;
  const Vec7 mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  const Vec7 tau_lim = model.motors.torque_limit;

  Vec7 centre = mid, amp = Vec7::Zero(), freq = Vec7::Zero(), phase = Vec7::Zero();
  Vec7 offset = Vec7::Zero(), tau_walk = Vec7::Zero(), stuck = mid;
  Mode mode = Mode::Smooth;
  std::uint64_t segment_end = 0;
  double noise = 0.0, t = 0.0;
  int burst = 0;
  EstimatorInput in;
  EstimatorOutput out;
  estimator.reset(mid);

  std::uint64_t base_restarts = 0;
  r.min_eigenvalue = r.min_correlation_eigenvalue = std::numeric_limits<double>::infinity();
  const double t0 = cpuNs();
  for (std::uint64_t k = 0; k < options.steps; ++k) {
    if (k == segment_end) {
      mode = Mode(rng.below(int(Mode::Count)));
      segment_end = k + 50 + std::uint64_t(rng.below(4951));
      const double levels[] = {0.0, 3.5e-6, 4.2e-4, 1e-2, 0.1};
      noise = levels[rng.below(5)];
      for (int j = 0; j < kAllJoints; ++j) {
        amp(j) = 0.5 * half(j) * rng.uniform();
        freq(j) = 0.05 + 5.0 * rng.uniform();  // [Hz]
      }
      if (mode == Mode::StepInQ) {
        for (int j = 0; j < kAllJoints; ++j)
          centre(j) = mid(j) + 0.5 * half(j) * rng.symmetric();
      }
      offset.setZero();
      stuck = in.q_meas.allFinite() ? in.q_meas : centre;
      burst = 0;
    }

    if (mode == Mode::Repeats && burst > 0) {
      // The same sample again (as a device that stalls delivers it), time stamps irregular.
      --burst;
      in.t += dt * 3.0 * rng.uniform();
    } else {
      t += dt;
      in.t = t;
      for (int j = 0; j < kAllJoints; ++j) {
        phase(j) += 2.0 * kPi * freq(j) * dt;
        if (phase(j) > 2.0 * kPi) phase(j) -= 2.0 * kPi;
        in.q_meas(j) = centre(j) + amp(j) * std::sin(phase(j)) + noise * rng.normal();
        tau_walk(j) =
            std::clamp(tau_walk(j) + 0.02 * tau_lim(j) * rng.symmetric(), -tau_lim(j), tau_lim(j));
        in.tau_m(j) = tau_walk(j);
      }
      switch (mode) {
        case Mode::Smooth:
          break;
        case Mode::Jumps:
          if (rng.chance(0.02)) in.q_meas(rng.below(kAllJoints)) += 2.0 * rng.symmetric();
          if (rng.chance(0.002)) offset(rng.below(kAllJoints)) += 0.5 * rng.symmetric();
          in.q_meas += offset;
          break;
        case Mode::Stuck:
          in.q_meas = stuck;
          break;
        case Mode::NanSamples: {
          const double bad = rng.chance(0.5) ? std::numeric_limits<double>::quiet_NaN()
                                             : std::numeric_limits<double>::infinity();
          if (rng.chance(0.05)) in.q_meas(rng.below(kAllJoints)) = bad;
          if (rng.chance(0.01)) in.tau_m(rng.below(kAllJoints)) = -bad;
          break;
        }
        case Mode::TorqueLimits:
          for (int j = 0; j < kAllJoints; ++j)
            in.tau_m(j) = ((k / 50 + std::uint64_t(j)) % 2 ? 1.0 : -1.0) * tau_lim(j);
          break;
        case Mode::TorqueBeyond:
          for (int j = 0; j < kAllJoints; ++j)
            in.tau_m(j) = rng.symmetric() * (1.0 + 99.0 * rng.uniform()) * tau_lim(j);
          if (rng.chance(0.001)) in.tau_m(rng.below(kAllJoints)) = 1e6 * rng.symmetric();
          break;
        case Mode::Repeats:
          if (rng.chance(0.05)) burst = 1 + rng.below(50);
          break;
        case Mode::StepInQ:
          break;
        case Mode::OutOfRange:
          if (offset.isZero()) {
            for (int j = 0; j < kAllJoints; ++j)
              offset(j) = 20.0 * rng.symmetric();
          }
          in.q_meas += offset;
          break;
        case Mode::Count:
          break;
      }
    }

    const bool bad_input = !in.q_meas.allFinite() || !in.tau_m.allFinite();
    estimator.step(in, out);
    if (k == 0) base_restarts = out.restarts - (out.restarted ? 1 : 0);
    ++r.steps;
    r.nan_inputs += bad_input ? 1 : 0;
    r.invalid_outputs += out.valid ? 0 : 1;
    r.non_finite_outputs += outputFinite(out) ? 0 : 1;
    if (out.restarted) {
      ++r.restarts;
      ++r.restarts_by_reason[std::size_t(out.last_restart)];
      if (out.q != in.q_meas || !out.qd.isZero() || !out.qdd.isZero()) ++r.restart_mismatches;
    }
    if (options.covariance_every > 0 && (k + 1) % options.covariance_every == 0) {
      const CovarianceSummary c = estimator.covarianceSummary();
      if (c.applicable) {
        r.has_covariance = true;
        ++r.covariance_checks;
        r.min_eigenvalue = std::min(r.min_eigenvalue, c.min_eigenvalue);
        r.min_correlation_eigenvalue =
            std::min(r.min_correlation_eigenvalue, c.min_correlation_eigenvalue);
        r.max_asymmetry = std::max(r.max_asymmetry, c.max_asymmetry);
        if (!std::isfinite(c.min_eigenvalue)) r.min_eigenvalue = c.min_eigenvalue;
      }
    }
  }
  r.cpu_ns_per_step = r.steps > 0 ? (cpuNs() - t0) / double(r.steps) : 0.0;
  r.counter_consistent = out.restarts - base_restarts == r.restarts;
  if (!r.has_covariance) r.min_eigenvalue = r.min_correlation_eigenvalue = 0.0;
  return r;
}

}  // namespace hapticon::core
