// SPDX-License-Identifier: MIT
// The self-tuning's window, hand-over and search (estimation/self_tune_detail.hpp).

#include <time.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <iterator>
#include <limits>
#include <span>

#include "estimation/self_tune_detail.hpp"
#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/offline_tune.hpp"

namespace hapticon::core::detail {
namespace {

std::int64_t threadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

// The searches' budgets (filter runs over one window). The first search starts from the
// description's defaults, which may be many decades off (on `noisy` the best tau_ext_rw is 8
// decades below the default), so it spans +-3 decades; later ones start from the values in
// force with a grid of +-1 decade, so that a best point on the grid's edge moves the values a
// decade per window until the optimum is inside, and Nelder-Mead refines within it.
constexpr int kWideGrid = 7, kWideRefine = 16;
constexpr double kWideDecades = 3.0;
constexpr int kNarrowGrid = 3, kNarrowRefine = 8;
constexpr double kNarrowDecades = 1.0;
// Prediction horizons [s]. The model-based filters and ti-kf are best served by 2 and 5 ms.
constexpr double kShortHorizons[] = {0.002, 0.005};
// kf-pll's acceleration comes from a PLL after its velocity filter and moves a 2-5 ms prediction
// by too little to be seen (the auto-tune's known weakness, 1.7x off the optimum on `operator`),
// while over 50-100 ms the taps of `impacts` make any acceleration predict worse than none (the
// search put omega_n at its minimum: 4.7x). So its q̈ is scored directly instead: h² q̈(t)
// against the central second difference y(t + h) - 2 y(t) + y(t - h) of the window's
// measurements, a lagless acceleration from data, with h = 10 and 20 ms: long enough that the
// encoder's quantisation is small after division by h², short enough that the difference's bias on
// a 10 Hz motion, h² ω² / 12, is 3-13 % (docs/estimation-results.md, section 7).
constexpr double kCentralHorizons[] = {0.01, 0.02};
// On a window without acceleration that score favours the slowest PLL (probably because the
// reference's noise at t - h is also the filter's latest measurement), and on `static` it put
// omega_n at its minimum, 1 rad/s: the acceleration left by the previous tuning then decays over
// seconds (1.21x at 4 kHz). omega_n is kept at least half a decade above its minimum (3.2
// rad/s: 1.00x).
constexpr double kOmegaFloor = 3.1622776601683795;
// Under a white noise well above the description's (kNoiseJump), ti-kf and kf-pll predict 0.2
// and 0.4 s ahead: over a few ms the prediction error is the noise itself, and the slow filter
// that is best there (ti-kf on `noisy` at 4 kHz: jerk_noise at its lower bound) differs from a
// faster one only over longer horizons (docs/estimation-results.md).
constexpr double kNoiseHorizons[] = {0.2, 0.4};
constexpr double kSearchWarmupS = 0.5;  // of each window, not scored (the search's filter settles)

// White measurement noise of a window, independent of any filter: per joint 1-6 the third
// difference d = y[k+3] - 3 y[k+2] + 3 y[k+1] - y[k] has variance 20 sigma² for white noise of
// std sigma, while smooth motion adds only (jerk) T³ (1e-6 rad at 1 kHz for 1000 rad/s³). The
// median of |d| (0.6745 of its std for a Gaussian) is robust to the few samples of an impact;
// the estimate is the median over the joints. Quantisation of slow motion gives mostly d = 0:
// an estimate of 0, i.e. no white noise beyond the description's floor.
double whiteNoiseStd(const std::vector<EstimatorInput>& w) {
  if (w.size() < 16) return 0.0;
  std::vector<double> d(w.size() - 3), joint;
  for (int j = 0; j < kModelJoints; ++j) {
    for (std::size_t k = 0; k + 3 < w.size(); ++k) {
      d[k] = std::abs(w[k + 3].q_meas(j) - 3.0 * w[k + 2].q_meas(j) + 3.0 * w[k + 1].q_meas(j) -
                      w[k].q_meas(j));
    }
    auto mid = d.begin() + std::ptrdiff_t(d.size() / 2);
    std::nth_element(d.begin(), mid, d.end());
    joint.push_back(*mid / (0.6745 * std::sqrt(20.0)));
  }
  auto mid = joint.begin() + std::ptrdiff_t(joint.size() / 2);
  std::nth_element(joint.begin(), mid, joint.end());
  return *mid;
}

// A measured white noise well above the noise in force moves sigma_q there before the search:
// the search keeps sigma_q and chooses the ratios of the other intensities to it, within its
// grid, so the start must be of the right order (the paper's 0.1 rad against the encoder's
// 4e-4 rad default is 2.4 decades).
constexpr double kNoiseJump = 2.0;

// A window in which no joint moves carries no information about how the hand will move: tuned on
// it, the process noises fall toward zero (the best filter for a device at rest trusts the
// model entirely), and when the operator then moves the handle the filter lags until the next
// windows recover. Such a window is left alone: "at rest" is no joint of 1-6 moving more than
// kRestCounts encoder counts or kRestNoise times the window's white noise, peak to peak.
constexpr double kRestCounts = 20.0;
constexpr double kRestNoise = 10.0;

bool atRest(const std::vector<EstimatorInput>& w, double lsb, double white) {
  const double limit = std::max(kRestCounts * lsb, kRestNoise * white);
  for (int j = 0; j < kModelJoints; ++j) {
    double lo = w.front().q_meas(j), hi = lo;
    for (const EstimatorInput& x : w) {
      lo = std::min(lo, x.q_meas(j));
      hi = std::max(hi, x.q_meas(j));
    }
    if (hi - lo > limit) return false;
  }
  return true;
}

// The NIS rescale multiplies the noise intensities by one factor, which may carry one of them
// to the edge of its range (ti-kf on `smooth`: jerk_noise to its minimum 1, sigma_q to 7e-6).
// The next searches' grids are clipped there and can no longer lower that intensity's ratio to
// sigma_q. So after a search, when every scale key is free, the scale keys are moved together
// (their ratios, hence the estimates, unchanged) until each is at least kRangeMargin decades
// inside its range, as far as the ranges allow: a decade is what a later search may move.
constexpr double kRangeMargin = kNarrowDecades;

void keepInsideRanges(const std::vector<ParameterInfo>& schema, const std::vector<double>& start,
                      const std::vector<std::string>& scale_keys, std::vector<double>& result) {
  auto isScale = [&](const std::string& k) {
    return std::find(scale_keys.begin(), scale_keys.end(), k) != scale_keys.end();
  };
  auto valueOf = [&](std::size_t i) { return std::isnan(result[i]) ? start[i] : result[i]; };
  double lo = -std::numeric_limits<double>::infinity();  // log10 of the factor's bounds
  double hi = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < schema.size(); ++i) {
    const double v = valueOf(i);
    if (!isScale(schema[i].key) || !(v > 0.0) || !(schema[i].min_value > 0.0)) continue;
    lo = std::max(lo, std::log10(schema[i].min_value / v) + kRangeMargin);
    hi = std::min(hi, std::log10(schema[i].max_value / v) - kRangeMargin);
  }
  if (!(lo <= hi) || (lo <= 0.0 && hi >= 0.0)) return;  // impossible, or nothing to do
  const double f = std::pow(10.0, lo > 0.0 ? lo : hi);
  for (std::size_t i = 0; i < schema.size(); ++i) {
    const double v = valueOf(i);
    if (!isScale(schema[i].key) || !(v > 0.0)) continue;
    result[i] = std::clamp(v * f, schema[i].min_value, schema[i].max_value);
  }
}

}  // namespace

static_assert(SelfTuner::kWindowS + SelfTuner::kDelayS == kFirstTuneSeconds,
              "the public first-tune time is the first window plus its delay");

SelfTuner::SelfTuner(std::string estimator, const DeviceModel& model, double rate_hz,
                     std::vector<ParameterInfo> schema)
    : estimator_(std::move(estimator)),
      model_(model),
      rate_hz_(rate_hz),
      schema_(std::move(schema)),
      window_(std::size_t(std::lround(kWindowS * rate_hz))) {
  for (Job& j : jobs_) {
    j.samples.resize(window_);
    j.start.resize(schema_.size());
    j.pinned.resize(schema_.size());
    j.result.resize(schema_.size());
  }
}

void SelfTuner::record(const EstimatorInput& in, const std::vector<double>& values,
                       const std::vector<char>& pinned) {
  Job& fill = jobs_[fill_];
  fill.samples[fill_count_++] = in;
  if (fill_count_ < window_) return;
  fill_count_ = 0;
  if (state_.load(std::memory_order_acquire) != kIdle) {
    ++skipped_;  // the last search has not been used yet: this window is dropped
    return;
  }
  std::copy(values.begin(), values.end(), fill.start.begin());
  std::copy(pinned.begin(), pinned.end(), fill.pinned.begin());
  fill.wide = posted_ == 0;
  fill.due_t = in.t + kDelayS;
  fill.end_t = in.t;
  ++posted_;
  fill_ = 1 - fill_;
  state_.store(kPosted, std::memory_order_release);
  if (!async_) run();
}

bool SelfTuner::due(double t, std::vector<double>& values, const std::vector<char>& pinned,
                    bool discard) {
  if (state_.load(std::memory_order_acquire) != kDone) return false;
  const Job& job = jobs_[1 - fill_];
  if (discard || !job.ok) {
    state_.store(kIdle, std::memory_order_release);
    return false;
  }
  const double half_step = 0.5 / rate_hz_;
  // Not yet due, unless time went back (a new recording, a loop): then it is used at once.
  if (t + half_step < job.due_t && t + half_step >= job.end_t) return false;
  if (t > job.due_t + half_step) ++late_;
  bool changed = false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(job.result[i]) || pinned[i]) continue;
    changed = changed || values[i] != job.result[i];
    values[i] = job.result[i];
  }
  ++tunes_;
  last_tune_t_ = t;
  state_.store(kIdle, std::memory_order_release);
  return changed;
}

bool SelfTuner::run() {
  int expected = kPosted;
  if (!state_.compare_exchange_strong(expected, kRunning, std::memory_order_acq_rel)) return false;
  Job& job = jobs_[1 - fill_];
  const std::int64_t t0 = threadCpuNs();
  search(job);
  search_cpu_ns_.fetch_add(threadCpuNs() - t0, std::memory_order_relaxed);
  state_.store(kDone, std::memory_order_release);
  return true;
}

bool SelfTuner::searchNow(std::span<const EstimatorInput> samples, std::vector<double>& values,
                          const std::vector<char>& pinned) {
  Job job;
  job.samples.assign(samples.begin(), samples.end());
  job.start = values;
  job.pinned = pinned;
  job.wide = true;
  job.result.resize(schema_.size());
  const std::int64_t t0 = threadCpuNs();
  search(job);
  search_cpu_ns_.fetch_add(threadCpuNs() - t0, std::memory_order_relaxed);
  if (!job.ok) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isnan(job.result[i]) && !pinned[i]) values[i] = job.result[i];
  }
  ++posted_;  // the windows that follow start from these values: narrow searches
  ++tunes_;
  last_tune_t_ = samples.empty() ? 0.0 : samples.back().t;
  return true;
}

void SelfTuner::search(Job& job) {
  std::fill(job.result.begin(), job.result.end(), std::numeric_limits<double>::quiet_NaN());
  job.ok = false;
  auto isPinned = [&](const std::string& key) {
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      if (schema_[i].key == key) return job.pinned[i] != 0;
    }
    return true;  // not a parameter of this estimator: leave it alone
  };
  auto heavyNoise = [&](double w) {  // a white noise well above the description's
    for (const ParameterInfo& p : schema_) {
      if (p.key == "sigma_q") return w > kNoiseJump * p.default_value;
    }
    return false;
  };
  try {
    AutotuneOptions o;
    o.estimator = estimator_;
    const double white = whiteNoiseStd(job.samples);
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      if (schema_[i].key == "adapt" && job.start[i] > 1.5) {
        o.criterion = AutotuneCriterion::InnovationLikelihood;
      }
      // The model-based filters under a white noise well above the description's floor: their
      // model is then the plant's and the noise white, so the innovation likelihood is the
      // exact criterion, and the prediction error, swamped by the noise over a short window,
      // is not (on `noisy` at 1 kHz: 131x off the optimum against 1.19x).
      if (schema_[i].key == "sigma_q" && white > kNoiseJump * schema_[i].default_value &&
          (estimator_ == "nmkf" || estimator_ == "ekf")) {
        o.criterion = AutotuneCriterion::InnovationLikelihood;
      }
    }
    std::vector<std::string> keys = defaultAutotuneKeys(estimator_, o.criterion);
    // nmkf under that noise: sigma_q is known from the window's third differences (below),
    // and the likelihood chooses the two process noises instead, as the prediction error does.
    // The best filter there may carry the hand's motion by the input noise with tau_ext nearly
    // constant, which sigma_q and tau_ext_rw alone cannot reach (on `noisy`, seed 2: the
    // optimum's torque_noise is 9 times its default; 1.33x off it without, 1.01x with).
    const bool heavy = heavyNoise(white);
    if (estimator_ == "nmkf" && heavy && o.criterion == AutotuneCriterion::InnovationLikelihood) {
      keys = {"tau_ext_rw", "torque_noise"};
    }
    for (const std::string& k : keys) {
      if (!isPinned(k)) o.keys.push_back(k);
    }
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      if (schema_[i].key != "adapt") o.start[schema_[i].key] = job.start[i];
    }
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      if (schema_[i].key != "sigma_q" || job.pinned[i]) continue;
      if (white > kNoiseJump * job.start[i]) {
        o.start["sigma_q"] = std::clamp(white, schema_[i].min_value, schema_[i].max_value);
        job.result[i] = o.start["sigma_q"];
      }
    }
    // nmkf evaluates B, C, G and tau_s at the measured positions by default (the paper's
    // choice): on an encoder that is exact, but under a white noise well above the
    // description's it puts that noise straight into q̈ = B^-1 (tau_m + tau_s - G - C qd +
    // tau_ext), where no noise intensity can filter it (on `noisy`, 0.1 rad: the self-tuning's
    // q̈ RMSE 5.17 rad/s² at the measured positions, 3.52 at the filtered ones). It then uses its
    // filtered positions, as the ekf always does, and returns to the measured ones when the noise
    // is gone.
    if (estimator_ == "nmkf") {
      for (std::size_t i = 0; i < schema_.size(); ++i) {
        if (schema_[i].key != "filtered_positions" || job.pinned[i]) continue;
        job.result[i] = heavy ? 1.0 : 0.0;
        o.start["filtered_positions"] = job.result[i];
      }
    }
    const int bits = std::clamp(model_.encoders.bits_per_turn, 1, 40);
    if (atRest(job.samples, 2.0 * kPi / std::ldexp(1.0, bits), white)) {
      job.ok = true;  // the noise is seen at rest too; the process noises are not: they stay
      return;
    }
    bool scale_free = true;
    for (const std::string& k : autotuneScaleKeys(estimator_))
      scale_free = scale_free && !isPinned(k);
    bool joints_free = true;
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      if (schema_[i].key.rfind("tau_ext_rw_j", 0) == 0) joints_free = joints_free && !job.pinned[i];
    }
    if (o.keys.empty() && !scale_free) return;  // everything the search could move is pinned
    o.rescale = scale_free;
    o.per_joint = joints_free;
    o.grid_points = job.wide ? kWideGrid : kNarrowGrid;
    o.grid_decades = job.wide ? kWideDecades : kNarrowDecades;
    o.max_refine_evaluations = job.wide ? kWideRefine : kNarrowRefine;
    o.warmup_s = kSearchWarmupS;
    if ((estimator_ == "ti-kf" || estimator_ == "kf-pll") && heavy) {  // kNoiseHorizons
      o.horizons_s.assign(std::begin(kNoiseHorizons), std::end(kNoiseHorizons));
    } else if (estimator_ == "kf-pll") {
      o.horizons_s.assign(std::begin(kCentralHorizons), std::end(kCentralHorizons));
      o.central_acceleration = true;
    } else {
      o.horizons_s.assign(std::begin(kShortHorizons), std::end(kShortHorizons));
    }
    if (o.keys.empty()) {  // only the scale is free: a zero-width grid on the first key
      o.keys = defaultAutotuneKeys(estimator_, o.criterion);
      o.grid_points = 1;
      o.max_refine_evaluations = 0;
    }
    const AutotuneResult r =
        autotune(model_, rate_hz_, std::span<const EstimatorInput>(job.samples), o);
    if (!(r.cost < r.initial_cost) && !job.wide) {
      job.ok = true;  // nothing better on this window: the values in force (and a new sigma_q)
      return;
    }
    for (std::size_t i = 0; i < schema_.size(); ++i) {
      const auto it = r.parameters.find(schema_[i].key);
      if (it == r.parameters.end() || job.pinned[i] || !std::isfinite(it->second)) continue;
      job.result[i] = std::clamp(it->second, schema_[i].min_value, schema_[i].max_value);
    }
    if (scale_free) keepInsideRanges(schema_, job.start, autotuneScaleKeys(estimator_), job.result);
    if (o.central_acceleration) {
      for (std::size_t i = 0; i < schema_.size(); ++i) {
        if (schema_[i].key != "omega_n" || std::isnan(job.result[i])) continue;
        job.result[i] = std::max(job.result[i], schema_[i].min_value * kOmegaFloor);
      }
    }
    job.ok = true;
  } catch (const std::exception&) {
    job.ok = false;  // a window the search cannot use (e.g. too short): values kept
  }
}

}  // namespace hapticon::core::detail
