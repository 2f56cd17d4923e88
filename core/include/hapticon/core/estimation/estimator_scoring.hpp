// SPDX-License-Identifier: MIT
#pragma once
// How estimators are judged (docs/estimation.md, "How estimators are judged"): error figures
// against ground truth (RMSE over the steady state, max error, lag by cross-correlation), and
// consistency without ground truth (NIS against its chi-square bounds, innovation whiteness).
//
// Threads: pure functions; any thread. They allocate (offline analysis, not the real-time path),
// except the incremental NisAccumulator and the scalar statistics functions.

#include <cstddef>
#include <span>
#include <vector>

namespace hapticon::core {

// ------------------------------------------------------------------ statistics

// Quantile of the standard normal distribution at probability p in (0, 1) (Acklam's rational
// approximation refined by one Halley step on erfc; |error| < 1e-12).
double normalQuantile(double p);
// Regularised lower incomplete gamma P(a, x) (series / continued fraction).
double regularizedGammaP(double a, double x);
// Chi-square quantile x with P(chi²_dof <= x) = p, dof > 0, p in (0, 1): the Wilson-Hilferty
// approximation dof (1 - 2/(9 dof) + z_p sqrt(2/(9 dof)))³, then Newton on the exact CDF
// (regularizedGammaP) to |dP| < 1e-12, so it is exact for small dof too.
double chiSquareQuantile(double p, double dof);

// ------------------------------------------------------------------ error against truth

struct SignalScore {
  double rmse = 0.0;     // root mean square error over the scored samples (signal's unit)
  double max_abs = 0.0;  // max |error| over the scored samples
  double lag_s = 0.0;    // delay of the estimate behind the truth [s] (positive: estimate late)
  std::size_t samples = 0;
};

// The delay d [s] in [-max_lag_s, max_lag_s] that maximises the cross-correlation
// sum_k est[k] truth[k - d/dt] of the mean-removed signals over samples from `first` on,
// found at sample resolution and refined by a parabola through the peak and its neighbours.
// Returns 0 for constant signals.
double lagByCrossCorrelation(std::span<const double> estimate, std::span<const double> truth,
                             double dt, double max_lag_s, std::size_t first = 0);

// RMSE and max |error| over samples [first, n), and the lag (above). Sizes must match
// (std::invalid_argument otherwise).
SignalScore scoreSignal(std::span<const double> estimate, std::span<const double> truth, double dt,
                        std::size_t first, double max_lag_s = 0.05);

// ------------------------------------------------------------------ consistency

// Mean NIS over N samples with its two-sided 95 % bounds: N·mean ~ chi²(dof·N), so the bounds
// are chiSquareQuantile(0.025, dof N)/N and chiSquareQuantile(0.975, dof N)/N.
struct NisStats {
  double mean = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  std::size_t samples = 0;
  int dof = 0;
  bool consistent() const { return samples > 0 && mean >= lo && mean <= hi; }
};
NisStats nisStatistics(std::span<const double> nis, int dof, double confidence = 0.95);

// Normalised autocorrelation rho_j = sum (x_i - m)(x_{i+j} - m) / sum (x_i - m)², j = 1..max_lag,
// of a (normalised) innovation sequence, and the white-noise band +-1.96/sqrt(N).
struct Whiteness {
  std::vector<double> rho;        // rho[j-1] for lag j
  double bound = 0.0;             // 1.96 / sqrt(N)
  double fraction_outside = 0.0;  // share of lags with |rho_j| > bound (about 5 % if white)
};
Whiteness innovationWhiteness(std::span<const double> x, int max_lag);

}  // namespace hapticon::core
