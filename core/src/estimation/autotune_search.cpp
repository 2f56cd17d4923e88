// SPDX-License-Identifier: MIT
// The auto-tune's search stages (estimation/autotune_detail.hpp): the log10 box of the searched
// parameters, the grid and the restarted Nelder-Mead.

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "estimation/autotune_detail.hpp"

namespace hapticon::core::detail {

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

std::vector<double> minimise(const std::function<double(const std::vector<double>&)>& f,
                             const std::function<bool()>& stop, const LogSpace& s, int grid,
                             double decades, int refine, double& f_best) {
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

}  // namespace hapticon::core::detail
