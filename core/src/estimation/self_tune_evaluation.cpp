// SPDX-License-Identifier: MIT
// The self-tuning against fixed tunings (hapticon/core/estimation/self_tune_evaluation.hpp).

#include "hapticon/core/estimation/self_tune_evaluation.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::core {
namespace {

// Mean over joints 1-6 of the RMSE of `pick(output)` against `pick(truth)` over samples
// [first, n): computed here directly, apart from the scoring code.
template <typename Pick>
double rmseFrom(const std::vector<EstimatorOutput>& out, const std::vector<Vec7>& ref,
                std::size_t first, Pick pick) {
  Vec6 sq = Vec6::Zero();
  const std::size_t n = out.size();
  if (first >= n) return 0.0;
  for (std::size_t k = first; k < n; ++k)
    sq += (pick(out[k]) - ref[k]).template head<6>().cwiseAbs2();
  return (sq / double(n - first)).cwiseSqrt().mean();
}

SelfTuneScores scores(const std::vector<EstimatorOutput>& out, const EvaluationTruth& truth,
                      std::size_t first) {
  SelfTuneScores s;
  s.q = rmseFrom(out, truth.q, first, [](const EstimatorOutput& o) { return o.q; });
  s.qd = rmseFrom(out, truth.qd, first, [](const EstimatorOutput& o) { return o.qd; });
  s.qdd = rmseFrom(out, truth.qdd, first, [](const EstimatorOutput& o) { return o.qdd; });
  return s;
}

std::vector<EstimatorOutput> runAll(Estimator& e, std::span<const EstimatorInput> samples) {
  std::vector<EstimatorOutput> out(samples.size());
  e.reset(samples.front().q_meas);
  for (std::size_t k = 0; k < samples.size(); ++k)
    e.step(samples[k], out[k]);
  return out;
}

}  // namespace

SelfTuneEvaluation evaluateSelfTune(const DeviceModel& model, double rate_hz,
                                    std::span<const EstimatorInput> samples,
                                    const EvaluationTruth& truth,
                                    const SelfTuneEvaluationOptions& options) {
  const std::size_t n = samples.size();
  if (truth.q.size() != n || truth.qd.size() != n || truth.qdd.size() != n) {
    throw std::invalid_argument("evaluateSelfTune: truth has " + std::to_string(truth.q.size()) +
                                " samples, expected one per measurement (" + std::to_string(n) +
                                ")");
  }
  const std::size_t first = std::size_t(std::lround(options.warmup_s * rate_hz));
  if (n < 2 * first || n < 100) {
    throw std::invalid_argument("evaluateSelfTune: " + std::to_string(n) +
                                " samples (expected at least twice the " +
                                std::to_string(options.warmup_s) + " s warm-up)");
  }
  SelfTuneEvaluation r;
  r.estimator = options.estimator;

  auto adaptive = makeEstimator(options.estimator, model, rate_hz);
  adaptive->setParameter("adapt", options.adapt);
  std::vector<EstimatorOutput> a_out;
  const EvaluationReport rep =
      evaluateEstimator(*adaptive, samples, &truth, rate_hz, options.warmup_s, &a_out);
  r.adaptive = scores(a_out, truth, first);
  r.status = rep.self_tune;
  r.step_ns = rep.step_ns;
  r.search_ns_per_step = rep.search_ns_per_step;
  r.invalid = rep.invalid;
  r.restarts = rep.restarts;

  auto fixed = makeFixedEstimator(options.estimator, model, rate_hz);
  r.fixed_default = scores(runAll(*fixed, samples), truth, first);

  TruthTuneOptions to;
  to.estimator = options.estimator;
  to.warmup_s = options.warmup_s;
  to.grid_points = options.truth_grid_points;
  to.max_refine_evaluations = options.truth_refine;
  // Searched twice, from the description's defaults and from where the self-tuning ended (the
  // grid spans +-2 decades around its start, and the best fixed tuning may be farther from the
  // defaults than that, e.g. under the paper's noise): the better of the two is the optimum.
  const TruthTuneResult from_defaults = truthTune(model, rate_hz, samples, truth, to);
  for (const ParameterInfo& p : adaptive->parameters()) {
    if (p.adaptive) to.start[p.key] = adaptive->parameter(p.key);
  }
  const TruthTuneResult from_adapted = truthTune(model, rate_hz, samples, truth, to);
  // A tuning whose outputs are invalid for more than 1 % of the samples is not a candidate
  // (TruthTunePoint::feasible): a feasible one wins over one that is not.
  const TruthTunePoint& pa = from_adapted.best;
  const TruthTunePoint& pd = from_defaults.best;
  const bool second =
      pa.feasible() != pd.feasible() ? pa.feasible() : pa.rmse_qdd < pd.rmse_qdd;
  const TruthTuneResult& tt = second ? from_adapted : from_defaults;
  r.optimum_parameters = tt.best.parameters;
  auto best = makeFixedEstimator(options.estimator, model, rate_hz);
  if (second) {
    for (const auto& [k, v] : to.start)
      best->setParameter(k, v);
  }
  for (const auto& [k, v] : tt.best.parameters)
    best->setParameter(k, v);
  if (second) {  // the other start values are part of the optimum too
    for (const auto& [k, v] : to.start)
      r.optimum_parameters.emplace(k, v);
  }
  const std::vector<EstimatorOutput> b_out = runAll(*best, samples);
  r.optimum = scores(b_out, truth, first);
  for (std::size_t k = first; k < n; ++k)
    r.optimum_invalid += b_out[k].valid ? 0 : 1;
  r.optimum_restarts = b_out.back().restarts;
  r.ratio = r.optimum.qdd > 0.0 ? r.adaptive.qdd / r.optimum.qdd : 0.0;

  // The earliest start (on a grid) from which the self-tuning stays within tolerance.
  const double limit = 1.0 + options.tolerance;
  auto qdd = [](const EstimatorOutput& o) { return o.qdd; };
  for (double t = 0.0; t <= 0.5 * double(n) / rate_hz + 1e-9; t += options.warmup_step_s) {
    const std::size_t k0 = std::size_t(std::lround(t * rate_hz));
    const double a = rmseFrom(a_out, truth.qdd, k0, qdd);
    const double b = rmseFrom(b_out, truth.qdd, k0, qdd);
    if (a <= limit * b) {
      r.warmup_needed_s = t;
      break;
    }
  }
  return r;
}

}  // namespace hapticon::core
