// SPDX-License-Identifier: MIT
// truthTune(): the truth-based reference search the auto-tune is judged against
// (hapticon/core/estimation/autotune.hpp), minimising the RMSE against ground truth with the
// auto-tune's own search (estimation/autotune_detail.hpp).

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "estimation/autotune_detail.hpp"
#include "hapticon/core/estimation/autotune.hpp"

namespace hapticon::core {

TruthTuneResult truthTune(const DeviceModel& model, double rate_hz,
                          std::span<const EstimatorInput> samples, const EvaluationTruth& truth,
                          const TruthTuneOptions& options) {
  const std::vector<std::string> keys =
      options.keys.empty()
          ? defaultAutotuneKeys(options.estimator, AutotuneCriterion::PredictionError)
          : options.keys;
  int sig = -1;
  if (options.signal == "q") sig = 0;
  if (options.signal == "qd") sig = 1;
  if (options.signal == "qdd") sig = 2;
  if (sig < 0) {
    throw std::invalid_argument("truthTune: signal '" + options.signal +
                                "' (expected q, qd or qdd)");
  }
  const std::size_t n = samples.size();
  if (truth.q.size() != n || truth.qd.size() != n || truth.qdd.size() != n) {
    throw std::invalid_argument("truthTune: truth has " + std::to_string(truth.q.size()) +
                                " samples, expected one per measurement (" + std::to_string(n) +
                                ")");
  }
  const std::size_t first = std::size_t(std::lround(std::max(0.0, options.warmup_s) * rate_hz));
  if (first + 10 > n) {
    throw std::invalid_argument("truthTune: " + std::to_string(n) +
                                " samples is too few for a warm-up of " +
                                std::to_string(options.warmup_s) + " s");
  }
  auto est = makeFixedEstimator(options.estimator, model, rate_hz);
  for (const auto& [key, value] : options.start)
    est->setParameter(key, value);
  const detail::LogSpace space = detail::logSpace(*est, keys, "truthTune");

  TruthTuneResult result;
  result.estimator = options.estimator;
  result.signal = options.signal;
  long grid_total = 1;
  for (std::size_t i = 0; i < keys.size(); ++i)
    grid_total *= std::max(1, options.grid_points);
  const double total = double(grid_total + std::max(0, options.max_refine_evaluations) + 1);
  bool stop = false;

  auto score = [&](TruthTunePoint& p) {
    est->reset(samples.front().q_meas);
    EstimatorOutput out;
    Vec6 sq = Vec6::Zero(), sqd = Vec6::Zero(), sqdd = Vec6::Zero();
    p.invalid = 0;
    p.scored = n - first;
    for (std::size_t k = 0; k < n; ++k) {
      if (k % 1000 == 0 && detail::cancelled(options.cancel)) {
        stop = true;
        return detail::kInf;
      }
      est->step(samples[k], out);
      if (k < first) continue;
      if (!out.valid) ++p.invalid;
      sq += (out.q - truth.q[k]).head<6>().cwiseAbs2();
      sqd += (out.qd - truth.qd[k]).head<6>().cwiseAbs2();
      sqdd += (out.qdd - truth.qdd[k]).head<6>().cwiseAbs2();
    }
    const double m = double(n - first);
    p.rmse_q = (sq / m).cwiseSqrt().mean();
    p.rmse_qd = (sqd / m).cwiseSqrt().mean();
    p.rmse_qdd = (sqdd / m).cwiseSqrt().mean();
    p.parameters = detail::valuesOf(*est, keys);
    const double v = sig == 0 ? p.rmse_q : sig == 1 ? p.rmse_qd : p.rmse_qdd;
    // A restart outputs q̂ = q_meas and q̂̇ = q̂̈ = 0: a tuning the guard restarts often would win
    // by those outputs, not by its estimates (nmkf on `noisy`: restarted every other sample, q̈
    // RMSE 4.38 against 5.16 on its valid samples), so it is not a candidate.
    return std::isfinite(v) && p.feasible() ? v : detail::kInf;
  };
  auto evaluate = [&](const std::vector<double>& x) -> double {
    if (stop || detail::cancelled(options.cancel)) {
      stop = true;
      return detail::kInf;
    }
    detail::applyLog(*est, space, x);
    TruthTunePoint p;
    const double v = score(p);
    if (stop) return detail::kInf;
    result.trace.push_back(p);
    ++result.evaluations;
    if (detail::cancelled(options.cancel)) stop = true;
    if (options.progress) options.progress(std::min(1.0, result.evaluations / total));
    return v;
  };
  double f_best = evaluate(space.x0);
  if (!result.trace.empty()) result.start = result.trace.front();
  const std::vector<double> best = detail::minimise(
      evaluate, [&] { return stop; }, space, options.grid_points, options.grid_decades,
      options.max_refine_evaluations, f_best);
  detail::applyLog(*est, space, best);
  const std::map<std::string, double> chosen = detail::valuesOf(*est, keys);
  for (const TruthTunePoint& p : result.trace) {
    if (p.parameters == chosen) result.best = p;
  }
  if (result.best.parameters.empty()) (void)score(result.best);
  result.cancelled = stop;
  if (options.progress) options.progress(1.0);
  return result;
}

}  // namespace hapticon::core
