// SPDX-License-Identifier: MIT
// Scores of estimators: statistics, error against truth, consistency.

#include "hapticon/core/estimation/estimator_scoring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace hapticon::core {

double normalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("normalQuantile: p = " + std::to_string(p) +
                                " (expected 0 < p < 1)");
  }
  // Acklam's rational approximation.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  const double plow = 0.02425;
  double x;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // One Halley step on Phi(x) - p, Phi(x) = erfc(-x/sqrt2)/2.
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * 3.14159265358979323846) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double regularizedGammaP(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) {
    throw std::invalid_argument("regularizedGammaP: expected a > 0 and x >= 0");
  }
  if (x == 0.0) return 0.0;
  const double lg = std::lgamma(a);
  if (x < a + 1.0) {  // series
    double sum = 1.0 / a, term = sum, ap = a;
    for (int n = 0; n < 100000; ++n) {
      ap += 1.0;
      term *= x / ap;
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return sum * std::exp(-x + a * std::log(x) - lg);
  }
  // Continued fraction for Q(a, x) (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(-x + a * std::log(x) - lg) * h;
}

double chiSquareQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0)) {
    throw std::invalid_argument("chiSquareQuantile: expected 0 < p < 1 and dof > 0");
  }
  const double z = normalQuantile(p);
  const double h = 2.0 / (9.0 * dof);
  double x = dof * std::pow(std::max(1.0 - h + z * std::sqrt(h), 1e-3), 3);
  // Newton on the exact CDF; density of chi²(k) at x: x^(k/2-1) e^(-x/2) / (2^(k/2) Gamma(k/2)).
  const double k2 = 0.5 * dof;
  for (int it = 0; it < 100; ++it) {
    const double f = regularizedGammaP(k2, 0.5 * x) - p;
    if (std::abs(f) < 1e-13) break;
    const double logpdf = (k2 - 1.0) * std::log(x) - 0.5 * x - k2 * std::log(2.0) - std::lgamma(k2);
    double nx = x - f / std::exp(logpdf);
    if (!(nx > 0.0)) nx = 0.5 * x;
    x = nx;
  }
  return x;
}

double lagByCrossCorrelation(std::span<const double> estimate, std::span<const double> truth,
                             double dt, double max_lag_s, std::size_t first) {
  if (estimate.size() != truth.size()) {
    throw std::invalid_argument("lagByCrossCorrelation: estimate has " +
                                std::to_string(estimate.size()) + " samples, truth " +
                                std::to_string(truth.size()));
  }
  const long n = long(estimate.size());
  if (long(first) >= n || !(dt > 0.0)) return 0.0;
  // The estimate's samples k in [k0, k1) are compared with truth[k - d] for every d, so all
  // delays see the same estimate samples (no edge bias in the parabola).
  long max_lag = std::max(1L, long(std::floor(max_lag_s / dt)));
  max_lag = std::min(max_lag, std::max(1L, (n - long(first)) / 4));
  const long k0 = long(first) + max_lag, k1 = n - max_lag;
  if (k1 - k0 < 3) return 0.0;
  double me = 0.0, mt = 0.0;
  for (long k = k0; k < k1; ++k)
    me += estimate[std::size_t(k)];
  for (long k = long(first); k < n; ++k)
    mt += truth[std::size_t(k)];
  me /= double(k1 - k0);
  mt /= double(n - long(first));
  // Normalised cross-correlation rho(d) = sum e_k t_{k-d} / sqrt(sum t_{k-d}²) (mean-removed):
  // by Cauchy-Schwarz it peaks where the shifted truth lines up with the estimate, and near the
  // peak it is a smooth quadratic in d, so the parabola refines it below a sample.
  auto corr = [&](long d) {
    double s = 0.0, tt = 0.0;
    for (long k = k0; k < k1; ++k) {
      const double tv = truth[std::size_t(k - d)] - mt;
      s += (estimate[std::size_t(k)] - me) * tv;
      tt += tv * tv;
    }
    return tt > 0.0 ? s / std::sqrt(tt) : 0.0;
  };
  // Coarse search every `stride` samples, then every sample around the coarse peak: the
  // correlation of band-limited signals is smooth over a few strides (a stride is 5 % of the
  // search range), and a full search costs (2 max_lag + 1) passes over the data.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> c(std::size_t(2 * max_lag + 1), nan);
  auto at = [&](long d) -> double& { return c[std::size_t(d + max_lag)]; };
  const long stride = std::max(1L, max_lag / 20);
  long best = 0;
  at(0) = corr(0);
  for (long d = -max_lag; d <= max_lag; d += stride) {
    if (std::isnan(at(d))) at(d) = corr(d);
    if (at(d) > at(best)) best = d;
  }
  const long coarse = best;
  for (long d = std::max(-max_lag, coarse - stride); d <= std::min(max_lag, coarse + stride); ++d) {
    if (std::isnan(at(d))) at(d) = corr(d);
    if (at(d) > at(best)) best = d;
  }
  for (long d = std::max(-max_lag, best - 1); d <= std::min(max_lag, best + 1); ++d) {
    if (std::isnan(at(d))) at(d) = corr(d);
  }
  if (!(at(best) > 0.0)) return 0.0;
  double frac = 0.0;
  if (best > -max_lag && best < max_lag) {
    const double ym = at(best - 1), y0 = at(best), yp = at(best + 1);
    const double den = ym - 2.0 * y0 + yp;
    if (den < 0.0) frac = std::clamp(0.5 * (ym - yp) / den, -0.5, 0.5);
  }
  return (double(best) + frac) * dt;
}

SignalScore scoreSignal(std::span<const double> estimate, std::span<const double> truth, double dt,
                        std::size_t first, double max_lag_s) {
  if (estimate.size() != truth.size()) {
    throw std::invalid_argument("scoreSignal: estimate has " + std::to_string(estimate.size()) +
                                " samples, truth " + std::to_string(truth.size()));
  }
  SignalScore s;
  double sum = 0.0;
  for (std::size_t k = first; k < estimate.size(); ++k) {
    const double e = estimate[k] - truth[k];
    sum += e * e;
    s.max_abs = std::max(s.max_abs, std::abs(e));
    ++s.samples;
  }
  s.rmse = s.samples ? std::sqrt(sum / double(s.samples)) : 0.0;
  s.lag_s = lagByCrossCorrelation(estimate, truth, dt, max_lag_s, first);
  return s;
}

NisStats nisStatistics(std::span<const double> nis, int dof, double confidence) {
  if (dof <= 0 || !(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("nisStatistics: expected dof > 0 and 0 < confidence < 1");
  }
  NisStats s;
  s.dof = dof;
  s.samples = nis.size();
  if (nis.empty()) return s;
  double sum = 0.0;
  for (double v : nis)
    sum += v;
  const double n = double(nis.size());
  s.mean = sum / n;
  const double alpha = 1.0 - confidence;
  s.lo = chiSquareQuantile(alpha / 2, dof * n) / n;
  s.hi = chiSquareQuantile(1 - alpha / 2, dof * n) / n;
  return s;
}

Whiteness innovationWhiteness(std::span<const double> x, int max_lag) {
  Whiteness w;
  const std::size_t n = x.size();
  if (n < 2 || max_lag < 1) return w;
  double m = 0.0;
  for (double v : x)
    m += v;
  m /= double(n);
  double c0 = 0.0;
  for (double v : x)
    c0 += (v - m) * (v - m);
  w.bound = 1.96 / std::sqrt(double(n));
  int outside = 0;
  for (int j = 1; j <= max_lag; ++j) {
    double c = 0.0;
    for (std::size_t i = 0; i + std::size_t(j) < n; ++i)
      c += (x[i] - m) * (x[i + std::size_t(j)] - m);
    const double rho = c0 > 0.0 ? c / c0 : 0.0;
    w.rho.push_back(rho);
    if (std::abs(rho) > w.bound) ++outside;
  }
  w.fraction_outside = double(outside) / max_lag;
  return w;
}

}  // namespace hapticon::core
