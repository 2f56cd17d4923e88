// SPDX-License-Identifier: MIT
// Auto-tune without ground truth (multi-step prediction error, or innovation maximum
// likelihood; hapticon/core/estimation/autotune.hpp): the keys tuned per estimator and the
// stages of autotune() (search, per-joint multipliers, maximum-likelihood rescale). The
// criteria are in autotune_cost.cpp, the search in autotune_search.cpp, the truth-based
// reference in truth_tune.cpp.

#include "hapticon/core/estimation/autotune.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "estimation/autotune_detail.hpp"

namespace hapticon::core {

using detail::applyLog;
using detail::cancelled;
using detail::kInf;
using detail::LogSpace;
using detail::logSpace;
using detail::minimise;
using detail::valuesOf;

const char* toString(AutotuneCriterion c) {
  return c == AutotuneCriterion::PredictionError ? "prediction" : "likelihood";
}

AutotuneCriterion autotuneCriterionFromString(const std::string& text) {
  if (text == "prediction") return AutotuneCriterion::PredictionError;
  if (text == "likelihood") return AutotuneCriterion::InnovationLikelihood;
  throw std::invalid_argument("autotune criterion '" + text +
                              "' (expected prediction or likelihood)");
}

std::vector<std::string> defaultAutotuneKeys(const std::string& estimator,
                                             AutotuneCriterion criterion) {
  if (criterion == AutotuneCriterion::InnovationLikelihood) {
    if (estimator == "nmkf" || estimator == "ekf") return {"sigma_q", "tau_ext_rw"};
    if (estimator == "ti-kf") return {"sigma_q", "jerk_noise"};
    if (estimator == "kf-pll") return {"sigma_q", "accel_noise"};
    throw std::invalid_argument("autotune: estimator '" + estimator +
                                "' has no innovation to tune on by likelihood (expected nmkf, "
                                "ti-kf or kf-pll, or the prediction criterion)");
  }
  if (estimator == "nmkf" || estimator == "ekf") return {"tau_ext_rw", "torque_noise"};
  if (estimator == "ti-kf") return {"jerk_noise"};
  if (estimator == "kf-pll") return {"accel_noise", "omega_n"};
  if (estimator == "fd-lpf") return {"cutoff_hz", "cutoff_acc_hz"};
  if (estimator == "window") return {"window_s"};
  if (estimator == "levant") return {"lipschitz"};
  if (estimator == "levant-tanh") return {"lipschitz", "eps"};
  std::string known;
  for (const std::string& n : estimatorNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("autotune: no default parameters to tune for estimator '" +
                              estimator + "' (known: " + known + ")");
}

std::vector<std::string> autotuneScaleKeys(const std::string& estimator) {
  if (estimator == "nmkf" || estimator == "ekf") {
    return {"sigma_q", "tau_ext_rw", "torque_noise", "gripper_jerk"};
  }
  if (estimator == "ti-kf") return {"sigma_q", "jerk_noise", "bias_rw"};
  if (estimator == "kf-pll") return {"sigma_q", "accel_noise"};
  return {};
}

AutotuneResult autotune(const DeviceModel& model, double rate_hz,
                        std::span<const EstimatorInput> samples, const AutotuneOptions& options) {
  const bool pem = options.criterion == AutotuneCriterion::PredictionError;
  const std::vector<std::string> keys =
      options.keys.empty() ? defaultAutotuneKeys(options.estimator, options.criterion)
                           : options.keys;
  auto est = makeFixedEstimator(options.estimator, model, rate_hz);
  for (const auto& [key, value] : options.start)
    est->setParameter(key, value);

  const std::size_t warmup = std::size_t(std::max(0.0, options.warmup_s) * rate_hz);
  if (samples.size() < 2 * warmup + 10) {
    throw std::invalid_argument("autotune: " + std::to_string(samples.size()) +
                                " samples is too few (expected at least " +
                                std::to_string(2 * warmup + 10) + ", two warm-ups of " +
                                std::to_string(options.warmup_s) + " s)");
  }
  std::vector<std::size_t> horizons;
  if (pem) {
    if (options.horizons_s.empty()) {
      throw std::invalid_argument("autotune: no prediction horizon (expected at least one)");
    }
    for (double h : options.horizons_s) {
      const long n = std::isfinite(h) ? std::lround(h * rate_hz) : 0;
      if (n < 1 || std::size_t(n) + warmup + 10 > samples.size()) {
        throw std::invalid_argument(
            "autotune: prediction horizon " + std::to_string(h) + " s (expected at least one " +
            "sample, " + std::to_string(1.0 / rate_hz) + " s, and well inside the " +
            std::to_string(double(samples.size()) / rate_hz) + " s of data)");
      }
      horizons.push_back(std::size_t(n));
    }
  }
  const LogSpace space = logSpace(*est, keys, "autotune");
  const std::size_t d = keys.size();

  AutotuneResult result;
  result.estimator = options.estimator;
  result.criterion = options.criterion;
  result.samples = samples.size() - warmup;
  const int grid = std::max(1, options.grid_points);
  long grid_total = 1;
  for (std::size_t i = 0; i < d; ++i)
    grid_total *= grid;
  const double total =
      double(grid_total + std::max(0, options.max_refine_evaluations) + 3 + (pem ? 10 : 0));
  bool stop = false;
  auto report = [&] {
    ++result.evaluations;
    if (cancelled(options.cancel)) stop = true;
    if (options.progress) options.progress(std::min(1.0, result.evaluations / total));
  };
  auto run = [&]() -> PredictionErrorStats {
    if (pem)
      return predictionErrors(*est, samples, warmup, horizons, options.cancel,
                              options.central_acceleration);
    PredictionErrorStats st;
    st.log_likelihood = innovationLogLikelihood(*est, samples, warmup, options.cancel);
    st.has_innovation = true;
    st.cost = std::isfinite(st.log_likelihood) ? -st.log_likelihood : kInf;
    return st;
  };
  auto evaluate = [&](const std::vector<double>& x) -> double {
    if (stop || cancelled(options.cancel)) {
      stop = true;
      return kInf;
    }
    applyLog(*est, space, x);
    const double c = run().cost;
    report();
    return c;
  };

  // Start point (also gives the initial likelihood).
  applyLog(*est, space, space.x0);
  result.initial = valuesOf(*est, keys);
  const PredictionErrorStats st0 = run();
  report();
  result.initial_cost = st0.cost;
  result.initial_log_likelihood = st0.has_innovation ? st0.log_likelihood : 0.0;
  double f_best = st0.cost;
  std::vector<double> best = minimise(
      evaluate, [&] { return stop; }, space, grid, options.grid_decades,
      options.max_refine_evaluations, f_best);

  // The chosen point, rescaled if asked, then its statistics.
  applyLog(*est, space, best);
  std::vector<std::string> out_keys = keys;

  // Per-joint multipliers of tau_ext_rw (nmkf): every grid run scores all joints at once.
  constexpr int kJointGrid = 9;
  if (pem && options.per_joint && !stop && options.estimator == "nmkf") {
    std::array<std::string, kModelJoints> jkeys;
    std::array<double, kModelJoints> base{};
    for (int j = 0; j < kModelJoints; ++j) {
      jkeys[std::size_t(j)] = "tau_ext_rw_j" + std::to_string(j + 1);
      base[std::size_t(j)] = est->parameter(jkeys[std::size_t(j)]);
    }
    auto setFactors = [&](const std::array<double, kModelJoints>& f) {
      for (std::size_t j = 0; j < jkeys.size(); ++j) {
        double lo_v = 0, hi_v = 0;
        for (const ParameterInfo& p : est->parameters()) {
          if (p.key == jkeys[j]) {
            lo_v = p.min_value;
            hi_v = p.max_value;
          }
        }
        est->setParameter(jkeys[j], std::clamp(base[j] * f[j], lo_v, hi_v));
      }
    };
    std::array<std::array<double, kJointGrid>, kModelJoints> jc{};
    std::array<double, kJointGrid> lf{};
    for (int g = 0; g < kJointGrid && !stop; ++g) {
      lf[std::size_t(g)] = -1.0 + 2.0 * g / (kJointGrid - 1);
      std::array<double, kModelJoints> f;
      f.fill(std::pow(10.0, lf[std::size_t(g)]));
      setFactors(f);
      const PredictionErrorStats sg = predictionErrors(
          *est, samples, warmup, horizons, options.cancel, options.central_acceleration);
      report();
      for (std::size_t j = 0; j < f.size(); ++j)
        jc[j][std::size_t(g)] = std::isfinite(sg.cost) ? sg.joint_cost[j] : kInf;
    }
    if (!stop) {
      std::array<double, kModelJoints> f;
      for (std::size_t j = 0; j < f.size(); ++j) {
        std::size_t m = 0;
        for (std::size_t g = 1; g < kJointGrid; ++g) {
          if (jc[j][g] < jc[j][m]) m = g;
        }
        double x = lf[m];
        if (m > 0 && m + 1 < kJointGrid) {  // parabola through the three points around m
          const double a = jc[j][m - 1], b = jc[j][m], c = jc[j][m + 1];
          const double den = a - 2 * b + c;
          const double step = lf[1] - lf[0];
          if (den > 0) x += std::clamp(0.5 * (a - c) / den, -0.5, 0.5) * step;
        }
        f[j] = std::pow(10.0, x);
      }
      setFactors(f);
      const double c_joint = predictionErrors(*est, samples, warmup, horizons, options.cancel,
                                              options.central_acceleration)
                                 .cost;
      report();
      if (c_joint < f_best && !stop) {
        f_best = c_joint;
        for (std::size_t j = 0; j < jkeys.size(); ++j) {
          out_keys.push_back(jkeys[j]);
          result.initial[jkeys[j]] = base[j];
        }
      } else {
        setFactors({1, 1, 1, 1, 1, 1});  // back to the common intensity
      }
    } else {
      setFactors({1, 1, 1, 1, 1, 1});
    }
  }
  // Statistics at the chosen point (the likelihood criterion gets its NIS from a 1-sample run).
  const std::vector<std::size_t> stat_horizons = pem ? horizons : std::vector<std::size_t>{1};
  PredictionErrorStats st = predictionErrors(*est, samples, warmup, stat_horizons, nullptr,
                                             pem ? options.central_acceleration : false);
  if (!stop) report();
  const std::vector<std::string> scale_keys = autotuneScaleKeys(options.estimator);
  if (pem && options.rescale && !stop && st.has_innovation && st.nis_mean > 0.0 &&
      !scale_keys.empty()) {
    double c = std::sqrt(st.nis_mean / kModelJoints);
    for (const std::string& key : scale_keys) {
      const double v = est->parameter(key);
      if (!(v > 0.0)) continue;
      for (const ParameterInfo& p : est->parameters()) {
        if (p.key == key) c = std::clamp(c, p.min_value / v, p.max_value / v);
      }
    }
    // The scaled keys join the result; their initial values are the start values.
    auto fresh = makeFixedEstimator(options.estimator, model, rate_hz);
    for (const auto& [key, value] : options.start)
      fresh->setParameter(key, value);
    for (const std::string& key : scale_keys) {
      if (!(est->parameter(key) > 0.0)) continue;
      if (std::find(out_keys.begin(), out_keys.end(), key) == out_keys.end()) {
        out_keys.push_back(key);
        result.initial[key] = fresh->parameter(key);
      }
    }
    for (const std::string& key : out_keys) {
      if (std::find(scale_keys.begin(), scale_keys.end(), key) == scale_keys.end()) continue;
      const double v = est->parameter(key);
      if (v > 0.0) est->setParameter(key, v * c);
    }
    result.scale = c;
    st = predictionErrors(*est, samples, warmup, horizons, nullptr, options.central_acceleration);
    report();
  }
  result.cancelled = stop;
  result.parameters = valuesOf(*est, out_keys);
  result.cost = pem ? st.cost : f_best;
  if (pem) result.prediction_rms = st.rms;
  result.log_likelihood = pem ? (st.has_innovation ? st.log_likelihood : 0.0) : -f_best;
  result.nis_mean = st.has_innovation ? st.nis_mean : 0.0;
  if (options.progress) options.progress(1.0);
  return result;
}

}  // namespace hapticon::core
