// Innovation maximum-likelihood auto-tune (hapticon/core/autotune.hpp).

#include "hapticon/core/autotune.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hapticon::core {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

bool cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

std::vector<std::string> defaultKeys(const std::string& estimator) {
  if (estimator == "nmkf") return {"sigma_q", "tau_ext_rw"};
  if (estimator == "ti-kf") return {"sigma_q", "jerk_noise"};
  if (estimator == "kf-pll") return {"sigma_q", "accel_noise"};
  throw std::invalid_argument("autotune: estimator '" + estimator +
                              "' has no innovation to tune on (expected nmkf, ti-kf or kf-pll)");
}

}  // namespace

double innovationLogLikelihood(Estimator& estimator, std::span<const EstimatorInput> samples,
                               std::size_t warmup, const std::atomic<bool>* cancel) {
  if (samples.empty()) return kNegInf;
  estimator.reset(samples.front().q_meas);
  EstimatorOutput out;
  double ll = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % 1000 == 0 && cancelled(cancel)) return kNegInf;
    estimator.step(samples[k], out);
    if (k < warmup) continue;
    if (!out.has_innovation) return kNegInf;
    const Eigen::LLT<Mat6> llt(out.innovation_cov);
    if (llt.info() != Eigen::Success) return kNegInf;
    const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    ll += -0.5 * (logdet + out.innovation.dot(llt.solve(out.innovation)));
  }
  return std::isfinite(ll) ? ll : kNegInf;
}

AutotuneResult autotune(const DeviceModel& model, double rate_hz,
                        std::span<const EstimatorInput> samples, const AutotuneOptions& options) {
  const std::vector<std::string> keys =
      options.keys.empty() ? defaultKeys(options.estimator) : options.keys;
  auto est = makeEstimator(options.estimator, model, rate_hz);
  for (const auto& [key, value] : options.start)
    est->setParameter(key, value);

  const std::size_t warmup = std::size_t(std::max(0.0, options.warmup_s) * rate_hz);
  if (samples.size() < 2 * warmup + 10) {
    throw std::invalid_argument("autotune: " + std::to_string(samples.size()) +
                                " samples is too few (expected at least " +
                                std::to_string(2 * warmup + 10) + ", two warm-ups of " +
                                std::to_string(options.warmup_s) + " s)");
  }
  // Parameter bounds and start in log10.
  const std::size_t d = keys.size();
  std::vector<double> lo(d), hi(d), x0(d);
  for (std::size_t i = 0; i < d; ++i) {
    const ParameterInfo* info = nullptr;
    for (const ParameterInfo& p : est->parameters()) {
      if (p.key == keys[i]) info = &p;
    }
    if (info == nullptr) {
      (void)est->parameter(keys[i]);  // throws the estimator's unknown-key error
      throw std::invalid_argument("autotune: unknown parameter '" + keys[i] + "'");
    }
    const double v = est->parameter(keys[i]);
    if (!(info->min_value > 0.0) || !(v > 0.0)) {
      throw std::invalid_argument("autotune: parameter '" + keys[i] +
                                  "' must be positive to be tuned on a log scale");
    }
    lo[i] = std::log10(info->min_value);
    hi[i] = std::log10(info->max_value);
    x0[i] = std::log10(v);
  }

  AutotuneResult result;
  result.estimator = options.estimator;
  result.samples = samples.size() - warmup;
  const int grid = std::max(1, options.grid_points);
  long grid_total = 1;
  for (std::size_t i = 0; i < d; ++i)
    grid_total *= grid;
  const double total = double(grid_total + options.max_refine_evaluations + 1);
  bool stop = false;

  auto evaluate = [&](const std::vector<double>& x) -> double {
    if (stop || cancelled(options.cancel)) {
      stop = true;
      return kNegInf;
    }
    for (std::size_t i = 0; i < d; ++i) {
      est->setParameter(keys[i], std::pow(10.0, std::clamp(x[i], lo[i], hi[i])));
    }
    const double ll = innovationLogLikelihood(*est, samples, warmup, options.cancel);
    ++result.evaluations;
    if (cancelled(options.cancel)) stop = true;
    if (options.progress) options.progress(std::min(1.0, result.evaluations / total));
    return ll;
  };

  std::vector<double> best = x0;
  double best_ll = evaluate(x0);
  result.initial_log_likelihood = best_ll;
  for (std::size_t i = 0; i < d; ++i)
    result.initial[keys[i]] = std::pow(10.0, x0[i]);

  // Grid: x0 +- grid_decades, clipped to the range.
  std::vector<double> glo(d), ghi(d);
  for (std::size_t i = 0; i < d; ++i) {
    glo[i] = std::max(lo[i], x0[i] - options.grid_decades);
    ghi[i] = std::min(hi[i], x0[i] + options.grid_decades);
  }
  std::vector<int> idx(d, 0);
  for (long g = 0; g < grid_total && !stop; ++g) {
    long rem = g;
    std::vector<double> x(d);
    for (std::size_t i = 0; i < d; ++i) {
      idx[i] = int(rem % grid);
      rem /= grid;
      x[i] = grid == 1 ? x0[i] : glo[i] + (ghi[i] - glo[i]) * idx[i] / (grid - 1);
    }
    const double ll = evaluate(x);
    if (ll > best_ll) {
      best_ll = ll;
      best = x;
    }
  }

  // Nelder-Mead from the best grid point, initial steps of half a grid spacing.
  if (!stop && options.max_refine_evaluations > 0) {
    std::vector<std::vector<double>> simplex(d + 1, best);
    std::vector<double> f(d + 1, best_ll);
    for (std::size_t i = 0; i < d; ++i) {
      const double step = grid > 1 ? 0.5 * (ghi[i] - glo[i]) / (grid - 1) : 0.25;
      simplex[i + 1][i] = std::clamp(best[i] + step, lo[i], hi[i]);
      if (simplex[i + 1][i] == best[i]) simplex[i + 1][i] = best[i] - step;
      f[i + 1] = evaluate(simplex[i + 1]);
    }
    int budget = options.max_refine_evaluations - int(d);
    // Maximisation: order by descending f.
    while (budget > 0 && !stop) {
      std::vector<std::size_t> order(d + 1);
      for (std::size_t i = 0; i <= d; ++i)
        order[i] = i;
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return f[a] > f[b]; });
      const std::size_t bi = order.front(), wi = order.back(), swi = order[d - 1];
      double spread = 0.0;
      for (std::size_t i = 0; i <= d; ++i) {
        for (std::size_t k = 0; k < d; ++k)
          spread = std::max(spread, std::abs(simplex[i][k] - simplex[bi][k]));
      }
      if (spread < 1e-3) break;  // 0.2 % in the parameter
      std::vector<double> centroid(d, 0.0);
      for (std::size_t i = 0; i <= d; ++i) {
        if (i == wi) continue;
        for (std::size_t k = 0; k < d; ++k)
          centroid[k] += simplex[i][k] / double(d);
      }
      auto along = [&](double t) {
        std::vector<double> x(d);
        for (std::size_t k = 0; k < d; ++k) {
          x[k] = std::clamp(centroid[k] + t * (simplex[wi][k] - centroid[k]), lo[k], hi[k]);
        }
        return x;
      };
      const std::vector<double> xr = along(-1.0);
      const double fr = evaluate(xr);
      --budget;
      if (fr > f[bi]) {
        const std::vector<double> xe = along(-2.0);
        const double fe = evaluate(xe);
        --budget;
        if (fe > fr) {
          simplex[wi] = xe;
          f[wi] = fe;
        } else {
          simplex[wi] = xr;
          f[wi] = fr;
        }
      } else if (fr > f[swi]) {
        simplex[wi] = xr;
        f[wi] = fr;
      } else {
        const std::vector<double> xc = fr > f[wi] ? along(-0.5) : along(0.5);
        const double fc = evaluate(xc);
        --budget;
        if (fc > std::max(fr, f[wi])) {
          simplex[wi] = xc;
          f[wi] = fc;
        } else {  // shrink toward the best
          for (std::size_t i = 0; i <= d && budget > 0; ++i) {
            if (i == bi) continue;
            for (std::size_t k = 0; k < d; ++k) {
              simplex[i][k] = simplex[bi][k] + 0.5 * (simplex[i][k] - simplex[bi][k]);
            }
            f[i] = evaluate(simplex[i]);
            --budget;
          }
        }
      }
    }
    for (std::size_t i = 0; i <= d; ++i) {
      if (f[i] > best_ll) {
        best_ll = f[i];
        best = simplex[i];
      }
    }
  }

  result.cancelled = stop;
  result.log_likelihood = best_ll;
  for (std::size_t i = 0; i < d; ++i) {
    result.parameters[keys[i]] = std::pow(10.0, std::clamp(best[i], lo[i], hi[i]));
  }
  if (options.progress) options.progress(1.0);
  return result;
}

}  // namespace hapticon::core
