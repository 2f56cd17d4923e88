// SPDX-License-Identifier: MIT
// Offline evaluation of an estimator (hapticon/core/estimation/estimator_evaluation.hpp).

#include "hapticon/core/estimation/estimator_evaluation.hpp"

#include <algorithm>
#include <ctime>
#include <stdexcept>
#include <string>

namespace hapticon::core {

EvaluationReport evaluateEstimator(Estimator& estimator, std::span<const EstimatorInput> in,
                                   const EvaluationTruth* truth, double rate_hz, double warmup_s,
                                   std::vector<EstimatorOutput>* outputs, double max_lag_s) {
  const std::size_t n = in.size();
  if (truth != nullptr &&
      (truth->q.size() != n || truth->qd.size() != n || truth->qdd.size() != n)) {
    throw std::invalid_argument("evaluateEstimator: truth has " + std::to_string(truth->q.size()) +
                                " samples, input " + std::to_string(n));
  }
  std::vector<EstimatorOutput> local;
  std::vector<EstimatorOutput>& out = outputs ? *outputs : local;
  out.assign(n, EstimatorOutput{});
  EvaluationReport r;
  if (n == 0) return r;
  estimator.reset(in.front().q_meas);
  // Thread CPU time, not wall time: the figure is the filter's cost, not the machine's load.
  auto cpuNs = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
  };
  // A synchronous self-tuning search runs inside the step that closes its window: its time is
  // the search's (reported apart), not the filter's step cost.
  const double search0 = estimator.selfTuneStatus().search_cpu_s;
  const double t0 = cpuNs();
  for (std::size_t k = 0; k < n; ++k) {
    estimator.step(in[k], out[k]);
  }
  r.self_tune = estimator.selfTuneStatus();
  const double search_ns = (r.self_tune.search_cpu_s - search0) * 1e9;
  r.step_ns = (cpuNs() - t0 - search_ns) / double(n);
  r.search_ns_per_step = search_ns / double(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (!out[k].restarted) continue;
    ++r.restarts;
    ++r.restarts_by_reason[std::size_t(out[k].last_restart)];
  }

  const std::size_t first =
      std::min(n, std::size_t(std::lround(std::max(0.0, warmup_s) * rate_hz)));
  r.samples = n - first;
  for (std::size_t k = first; k < n; ++k)
    r.invalid += out[k].valid ? 0 : 1;
  const double dt = 1.0 / rate_hz;

  if (truth != nullptr) {
    r.has_truth = true;
    std::vector<double> e(n), t(n);
    auto summarise = [&](SignalSummary& s, auto estimate, const std::vector<Vec7>& ref) {
      s = SignalSummary{};
      for (int j = 0; j < kModelJoints; ++j) {
        for (std::size_t k = 0; k < n; ++k) {
          e[k] = estimate(out[k])(j);
          t[k] = ref[k](j);
        }
        const SignalScore sc = scoreSignal(e, t, dt, first, max_lag_s);
        s.per_joint[std::size_t(j)] = sc;
        s.rmse += sc.rmse / kModelJoints;
        s.lag_s += sc.lag_s / kModelJoints;
        s.max_abs = std::max(s.max_abs, sc.max_abs);
      }
    };
    summarise(
        r.q, [](const EstimatorOutput& o) -> const Vec7& { return o.q; }, truth->q);
    summarise(
        r.qd, [](const EstimatorOutput& o) -> const Vec7& { return o.qd; }, truth->qd);
    summarise(
        r.qdd, [](const EstimatorOutput& o) -> const Vec7& { return o.qdd; }, truth->qdd);
  }

  if (first < n && out[first].has_innovation) {
    r.has_nis = true;
    std::vector<double> nis;
    nis.reserve(n - first);
    for (std::size_t k = first; k < n; ++k)
      nis.push_back(out[k].nis);
    r.nis = nisStatistics(nis, kModelJoints);
    std::vector<double> x(n - first);
    double outside = 0.0;
    for (int j = 0; j < kModelJoints; ++j) {
      for (std::size_t k = first; k < n; ++k) {
        const double s = out[k].innovation_cov(j, j);
        x[k - first] = s > 0 ? out[k].innovation(j) / std::sqrt(s) : 0.0;
      }
      outside += innovationWhiteness(x, 20).fraction_outside / kModelJoints;
    }
    r.whiteness_outside = outside;
  }
  return r;
}

}  // namespace hapticon::core
