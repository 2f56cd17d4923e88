// SPDX-License-Identifier: MIT
// Auto-tune without ground truth (multi-step prediction error, or innovation maximum
// likelihood) and the truth-based reference search (hapticon/core/estimation/autotune.hpp).

#include "hapticon/core/estimation/autotune.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hapticon::core {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

// Bounds and start of the searched keys, in log10 of the value.
struct LogSpace {
  std::vector<std::string> keys;
  std::vector<double> lo, hi, x0;
  std::vector<double> vmin, vmax;  // the range itself (10^hi may round above it)
};

LogSpace logSpace(const Estimator& est, const std::vector<std::string>& keys, const char* who) {
  LogSpace s;
  s.keys = keys;
  for (const std::string& key : keys) {
    const ParameterInfo* info = nullptr;
    for (const ParameterInfo& p : est.parameters()) {
      if (p.key == key) info = &p;
    }
    if (info == nullptr) {
      (void)est.parameter(key);  // throws the estimator's unknown-key error
      throw std::invalid_argument(std::string(who) + ": unknown parameter '" + key + "'");
    }
    const double v = est.parameter(key);
    if (!(info->min_value > 0.0) || !(v > 0.0)) {
      throw std::invalid_argument(std::string(who) + ": parameter '" + key +
                                  "' must be positive to be tuned on a log scale (is " +
                                  std::to_string(v) + ")");
    }
    s.vmin.push_back(info->min_value);
    s.vmax.push_back(info->max_value);
    s.lo.push_back(std::log10(info->min_value));
    s.hi.push_back(std::log10(info->max_value));
    s.x0.push_back(std::log10(v));
  }
  return s;
}

void applyLog(Estimator& est, const LogSpace& s, const std::vector<double>& x) {
  for (std::size_t i = 0; i < s.keys.size(); ++i) {
    est.setParameter(s.keys[i], std::clamp(std::pow(10.0, std::clamp(x[i], s.lo[i], s.hi[i])),
                                           s.vmin[i], s.vmax[i]));
  }
}

// Minimises f over the box [lo, hi] (log10 of the parameters): a grid of `grid` points per
// coordinate over x0 +- decades (clipped), then Nelder-Mead from the best grid point with
// initial steps of half a grid spacing. f returns +inf for a failed run; `stop()` ends the
// search early. Returns the best point; f_best its value.
template <class F, class Stop>
std::vector<double> minimise(F&& f, Stop&& stop, const LogSpace& s, int grid, double decades,
                             int refine, double& f_best) {
  const std::size_t d = s.x0.size();
  std::vector<double> best = s.x0;
  grid = std::max(1, grid);
  std::vector<double> glo(d), ghi(d);
  for (std::size_t i = 0; i < d; ++i) {
    glo[i] = std::max(s.lo[i], s.x0[i] - decades);
    ghi[i] = std::min(s.hi[i], s.x0[i] + decades);
  }
  long grid_total = 1;
  for (std::size_t i = 0; i < d; ++i)
    grid_total *= grid;
  for (long g = 0; g < grid_total && !stop(); ++g) {
    long rem = g;
    std::vector<double> x(d);
    for (std::size_t i = 0; i < d; ++i) {
      const int idx = int(rem % grid);
      rem /= grid;
      x[i] = grid == 1 ? s.x0[i] : glo[i] + (ghi[i] - glo[i]) * idx / (grid - 1);
    }
    const double v = f(x);
    if (v < f_best) {
      f_best = v;
      best = x;
    }
  }
  if (stop() || refine <= 0 || d == 0) return best;

  // Nelder-Mead, restarted from the best point with a fresh simplex while budget is left and a
  // pass still improves (a collapsed simplex is the method's usual failure).
  int budget = refine;
  while (budget > int(d) && !stop()) {
    const double pass_start = f_best;
    std::vector<std::vector<double>> simplex(d + 1, best);
    std::vector<double> fs(d + 1, f_best);
    for (std::size_t i = 0; i < d && !stop(); ++i) {
      const double step = grid > 1 ? 0.5 * (ghi[i] - glo[i]) / (grid - 1) : 0.25;
      simplex[i + 1][i] = std::clamp(best[i] + step, s.lo[i], s.hi[i]);
      if (simplex[i + 1][i] == best[i]) simplex[i + 1][i] = best[i] - step;
      fs[i + 1] = f(simplex[i + 1]);
    }
    budget -= int(d);
    while (budget > 0 && !stop()) {
      std::vector<std::size_t> order(d + 1);
      for (std::size_t i = 0; i <= d; ++i)
        order[i] = i;
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return fs[a] < fs[b]; });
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
          x[k] = std::clamp(centroid[k] + t * (simplex[wi][k] - centroid[k]), s.lo[k], s.hi[k]);
        }
        return x;
      };
      const std::vector<double> xr = along(-1.0);
      const double fr = f(xr);
      --budget;
      if (fr < fs[bi]) {
        const std::vector<double> xe = along(-2.0);
        const double fe = f(xe);
        --budget;
        if (fe < fr) {
          simplex[wi] = xe;
          fs[wi] = fe;
        } else {
          simplex[wi] = xr;
          fs[wi] = fr;
        }
      } else if (fr < fs[swi]) {
        simplex[wi] = xr;
        fs[wi] = fr;
      } else {
        const std::vector<double> xc = fr < fs[wi] ? along(-0.5) : along(0.5);
        const double fc = f(xc);
        --budget;
        if (fc < std::min(fr, fs[wi])) {
          simplex[wi] = xc;
          fs[wi] = fc;
        } else {  // shrink toward the best
          for (std::size_t i = 0; i <= d && budget > 0; ++i) {
            if (i == bi) continue;
            for (std::size_t k = 0; k < d; ++k) {
              simplex[i][k] = simplex[bi][k] + 0.5 * (simplex[i][k] - simplex[bi][k]);
            }
            fs[i] = f(simplex[i]);
            --budget;
          }
        }
      }
    }
    for (std::size_t i = 0; i <= d; ++i) {
      if (fs[i] < f_best) {
        f_best = fs[i];
        best = simplex[i];
      }
    }
    if (!(f_best < pass_start - 1e-9 * std::abs(pass_start))) break;
  }
  return best;
}

std::map<std::string, double> valuesOf(const Estimator& est, const std::vector<std::string>& k) {
  std::map<std::string, double> m;
  for (const std::string& key : k)
    m[key] = est.parameter(key);
  return m;
}

}  // namespace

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

PredictionErrorStats predictionErrors(Estimator& estimator, std::span<const EstimatorInput> samples,
                                      std::size_t warmup, std::span<const std::size_t> horizons,
                                      const std::atomic<bool>* cancel) {
  PredictionErrorStats st;
  const std::size_t nh = horizons.size();
  st.rms.assign(nh, 0.0);
  st.cost = kInf;
  std::size_t hmax = 0;
  for (std::size_t h : horizons) {
    if (h == 0) throw std::invalid_argument("predictionErrors: a horizon of 0 samples");
    hmax = std::max(hmax, h);
  }
  if (samples.empty() || nh == 0 || warmup + hmax >= samples.size()) return st;
  // Ring of the last hmax + 1 estimates (joints 1-6): q, qd, qdd and whether usable.
  const std::size_t ring = hmax + 1;
  std::vector<Vec6> rq(ring), rqd(ring), rqdd(ring);
  std::vector<char> rok(ring, 0);
  std::vector<double> sum(nh, 0.0);
  std::vector<Vec6> joint_sum(nh, Vec6::Zero());
  std::vector<std::size_t> count(nh, 0);
  const double dt = samples.size() > 1
                        ? (samples.back().t - samples.front().t) / double(samples.size() - 1)
                        : 0.0;
  estimator.reset(samples.front().q_meas);
  EstimatorOutput out;
  double ll = 0.0, nis = 0.0;
  std::size_t n_innov = 0;
  bool innovation_ok = true;
  bool finite = true;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % 1000 == 0 && cancelled(cancel)) return st;
    estimator.step(samples[k], out);
    const Vec6 y = samples[k].q_meas.head<6>();
    const bool y_ok = y.allFinite();
    const std::size_t slot = k % ring;
    rok[slot] = 0;
    if (k < warmup) continue;
    if (!out.valid) ++st.invalid;
    if (out.valid) {
      if (!(out.q.allFinite() && out.qd.allFinite() && out.qdd.allFinite())) finite = false;
      rq[slot] = out.q.head<6>();
      rqd[slot] = out.qd.head<6>();
      rqdd[slot] = out.qdd.head<6>();
      rok[slot] = 1;
    }
    if (y_ok) {
      for (std::size_t i = 0; i < nh; ++i) {
        const std::size_t h = horizons[i];
        if (k < warmup + h) continue;
        const std::size_t from = (k - h) % ring;
        if (!rok[from]) continue;
        const double th = double(h) * dt;
        const Vec6 e = y - (rq[from] + th * rqd[from] + 0.5 * th * th * rqdd[from]);
        sum[i] += e.squaredNorm();
        joint_sum[i] += e.cwiseAbs2();
        count[i] += 6;
      }
    }
    if (out.has_innovation && innovation_ok && out.valid) {
      const Eigen::LLT<Mat6> llt(out.innovation_cov);
      if (llt.info() != Eigen::Success) {
        innovation_ok = false;
      } else {
        const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
        const double q = out.innovation.dot(llt.solve(out.innovation));
        ll += -0.5 * (logdet + q);
        nis += q;
        ++n_innov;
      }
    }
  }
  const std::size_t scored = samples.size() - warmup;
  st.has_innovation = innovation_ok && n_innov > 0;
  if (st.has_innovation) {
    st.log_likelihood = std::isfinite(ll) ? ll : kNegInf;
    st.nis_mean = nis / double(n_innov);
  }
  if (!finite || st.invalid * 100 > scored) return st;
  double cost = 0.0;
  for (std::size_t i = 0; i < nh; ++i) {
    if (count[i] == 0) return st;
    st.rms[i] = std::sqrt(sum[i] / double(count[i]));
    cost += std::log(std::max(sum[i] / double(count[i]), 1e-300)) / double(nh);
    for (int j = 0; j < kModelJoints; ++j) {
      const double mse_j = joint_sum[i](j) / (double(count[i]) / kModelJoints);
      st.joint_cost[std::size_t(j)] += std::log(std::max(mse_j, 1e-300)) / double(nh);
    }
  }
  st.cost = std::isfinite(cost) ? cost : kInf;
  return st;
}

AutotuneResult autotune(const DeviceModel& model, double rate_hz,
                        std::span<const EstimatorInput> samples, const AutotuneOptions& options) {
  const bool pem = options.criterion == AutotuneCriterion::PredictionError;
  const std::vector<std::string> keys =
      options.keys.empty() ? defaultAutotuneKeys(options.estimator, options.criterion)
                           : options.keys;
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
    if (pem) return predictionErrors(*est, samples, warmup, horizons, options.cancel);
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
      const PredictionErrorStats sg =
          predictionErrors(*est, samples, warmup, horizons, options.cancel);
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
      const double c_joint = predictionErrors(*est, samples, warmup, horizons, options.cancel).cost;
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
  PredictionErrorStats st = predictionErrors(*est, samples, warmup, stat_horizons);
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
    auto fresh = makeEstimator(options.estimator, model, rate_hz);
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
    st = predictionErrors(*est, samples, warmup, horizons);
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

// ---------------------------------------------------------------- truth search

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
  auto est = makeEstimator(options.estimator, model, rate_hz);
  for (const auto& [key, value] : options.start)
    est->setParameter(key, value);
  const LogSpace space = logSpace(*est, keys, "truthTune");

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
    for (std::size_t k = 0; k < n; ++k) {
      if (k % 1000 == 0 && cancelled(options.cancel)) {
        stop = true;
        return kInf;
      }
      est->step(samples[k], out);
      if (k < first) continue;
      sq += (out.q - truth.q[k]).head<6>().cwiseAbs2();
      sqd += (out.qd - truth.qd[k]).head<6>().cwiseAbs2();
      sqdd += (out.qdd - truth.qdd[k]).head<6>().cwiseAbs2();
    }
    const double m = double(n - first);
    p.rmse_q = (sq / m).cwiseSqrt().mean();
    p.rmse_qd = (sqd / m).cwiseSqrt().mean();
    p.rmse_qdd = (sqdd / m).cwiseSqrt().mean();
    p.parameters = valuesOf(*est, keys);
    const double v = sig == 0 ? p.rmse_q : sig == 1 ? p.rmse_qd : p.rmse_qdd;
    return std::isfinite(v) ? v : kInf;
  };
  auto evaluate = [&](const std::vector<double>& x) -> double {
    if (stop || cancelled(options.cancel)) {
      stop = true;
      return kInf;
    }
    applyLog(*est, space, x);
    TruthTunePoint p;
    const double v = score(p);
    if (stop) return kInf;
    result.trace.push_back(p);
    ++result.evaluations;
    if (cancelled(options.cancel)) stop = true;
    if (options.progress) options.progress(std::min(1.0, result.evaluations / total));
    return v;
  };
  double f_best = evaluate(space.x0);
  if (!result.trace.empty()) result.start = result.trace.front();
  const std::vector<double> best = minimise(
      evaluate, [&] { return stop; }, space, options.grid_points, options.grid_decades,
      options.max_refine_evaluations, f_best);
  applyLog(*est, space, best);
  const std::map<std::string, double> chosen = valuesOf(*est, keys);
  for (const TruthTunePoint& p : result.trace) {
    if (p.parameters == chosen) result.best = p;
  }
  if (result.best.parameters.empty()) (void)score(result.best);
  result.cancelled = stop;
  if (options.progress) options.progress(1.0);
  return result;
}

}  // namespace hapticon::core
