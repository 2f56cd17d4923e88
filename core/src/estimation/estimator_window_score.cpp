// SPDX-License-Identifier: MIT
// Scores of an estimator over a window of samples (hapticon/core/estimation/estimator_window_score.hpp).

#include "hapticon/core/estimation/estimator_window_score.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

namespace hapticon::core {

std::size_t newestFiniteStart(const std::vector<const std::vector<double>*>& series) {
  if (series.empty()) return 0;
  const std::size_t n = series.front()->size();
  std::size_t k = n;
  while (k > 0) {
    bool finite = true;
    for (const std::vector<double>* s : series)
      finite = finite && std::isfinite((*s)[k - 1]);
    if (!finite) break;
    --k;
  }
  return k;
}

namespace {

void requireLength(const std::vector<double>& v, std::size_t n, const char* what) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string("scoreEstimatorWindow: ") + what + " has " +
                                std::to_string(v.size()) + " samples, expected " +
                                std::to_string(n));
  }
}

}  // namespace

WindowScore scoreEstimatorWindow(const EstimatorWindow& w, const WindowScoreOptions& o) {
  if (!(w.dt > 0.0)) {
    throw std::invalid_argument("scoreEstimatorWindow: dt = " + std::to_string(w.dt) +
                                " s (expected > 0)");
  }
  WindowScore r;
  const std::size_t min_n = std::max<std::size_t>(o.min_samples, 3);

  // Error against truth.
  bool all_truth = !w.joints.empty();
  for (const JointWindow& j : w.joints) {
    const std::size_t n = j.q.size();
    requireLength(j.qd, n, "qd");
    requireLength(j.qdd, n, "qdd");
    if (j.true_q.empty() && j.true_qd.empty() && j.true_qdd.empty()) {
      all_truth = false;
      continue;
    }
    requireLength(j.true_q, n, "true_q");
    requireLength(j.true_qd, n, "true_qd");
    requireLength(j.true_qdd, n, "true_qdd");
  }
  if (all_truth) {
    std::array<SignalScore, 3> sum{};
    bool ok = true;
    for (std::size_t ji = 0; ji < w.joints.size() && ok; ++ji) {
      const JointWindow& j = w.joints[ji];
      const std::array<const std::vector<double>*, 3> est{&j.q, &j.qd, &j.qdd};
      const std::array<const std::vector<double>*, 3> ref{&j.true_q, &j.true_qd, &j.true_qdd};
      const std::size_t first =
          newestFiniteStart({&j.q, &j.qd, &j.qdd, &j.true_q, &j.true_qd, &j.true_qdd});
      const std::size_t n = j.q.size();
      if (n - first < min_n) {
        ok = false;
        break;
      }
      for (std::size_t s = 0; s < 3; ++s) {
        const std::span<const double> e(est[s]->data() + first, n - first);
        const std::span<const double> t(ref[s]->data() + first, n - first);
        const SignalScore sc = scoreSignal(e, t, w.dt, 0, o.max_lag_s);
        sum[s].rmse += sc.rmse / double(w.joints.size());
        sum[s].lag_s += sc.lag_s / double(w.joints.size());
        sum[s].max_abs = std::max(sum[s].max_abs, sc.max_abs);
        if (ji == 0) sum[s].samples = sc.samples;
      }
    }
    if (ok) {
      r.has_truth = true;
      r.signal = sum;
    }
  }

  // NIS: every finite sample counts (the statistic needs no contiguity).
  std::vector<double> nis;
  nis.reserve(w.nis.size());
  for (double v : w.nis) {
    if (std::isfinite(v)) nis.push_back(v);
  }
  if (nis.size() >= min_n && w.nis_dof > 0) {
    r.has_nis = true;
    r.nis = nisStatistics(nis, w.nis_dof, o.confidence);
  }

  // Whiteness of each normalised innovation component over its newest gap-free stretch.
  if (!w.innovation.empty()) {
    std::vector<const std::vector<double>*> all;
    for (const std::vector<double>& c : w.innovation) {
      requireLength(c, w.innovation.front().size(), "innovation component");
      all.push_back(&c);
    }
    const std::size_t n = w.innovation.front().size();
    const std::size_t first = newestFiniteStart(all);
    const std::size_t m = n - first;
    if (m >= min_n && m > std::size_t(o.whiteness_lags) + 1) {
      r.has_whiteness = true;
      r.innovation_samples = m;
      for (const std::vector<double>& c : w.innovation) {
        const Whiteness wh =
            innovationWhiteness(std::span<const double>(c.data() + first, m), o.whiteness_lags);
        r.whiteness_outside += wh.fraction_outside / double(w.innovation.size());
        r.whiteness_bound = wh.bound;
        for (double rho : wh.rho)
          r.whiteness_max_rho = std::max(r.whiteness_max_rho, std::abs(rho));
      }
    }
  }
  return r;
}

}  // namespace hapticon::core
