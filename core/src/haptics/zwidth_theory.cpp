// SPDX-License-Identifier: MIT
#include "hapticon/core/haptics/zwidth_theory.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace hapticon::core {

namespace {

// The exact ZOH discretisation of m x'' + b x' = f over T:
//   x+ = x + phi v + gx f,  v+ = e v + gv f,
// e = exp(-aT), a = b/m, phi = (1 - e)/a, gv = phi/m, gx = (T - phi)/(a m); series for a T -> 0.
struct Zoh {
  double e, phi, gv, gx;
};

Zoh discretise(const OneDofPlant& p) {
  const double a = p.damping / p.mass;
  const double T = p.period;
  const double aT = a * T;
  Zoh z{};
  z.e = std::exp(-aT);
  if (aT < 1e-6) {
    // phi = T - a T^2/2 + a^2 T^3/6, (T - phi)/a = T^2/2 - a T^3/6 + a^2 T^4/24.
    z.phi = T * (1.0 - aT / 2.0 + aT * aT / 6.0);
    z.gx = T * T * (0.5 - aT / 6.0 + aT * aT / 24.0) / p.mass;
  } else {
    z.phi = -std::expm1(-aT) / a;
    z.gx = (T - z.phi) / (a * p.mass);
  }
  z.gv = z.phi / p.mass;
  return z;
}

}  // namespace

const char* validate(const OneDofPlant& p) {
  if (!(std::isfinite(p.mass) && p.mass > 0.0)) return "mass must be a positive number [kg]";
  if (!(std::isfinite(p.damping) && p.damping >= 0.0)) return "damping must be >= 0 [N·s/m]";
  if (!(std::isfinite(p.period) && p.period > 0.0)) return "period must be positive [s]";
  if (p.delay_cycles < 0 || p.delay_cycles > 16) return "delay_cycles must be in 0..16";
  return nullptr;
}

Eigen::MatrixXd wallClosedLoopMatrix(const OneDofPlant& p, double stiffness, double damping) {
  const Zoh z = discretise(p);
  const int d = p.delay_cycles;
  const int n = 3 + d;  // x_k, v_k, x_{k-1} .. x_{k-d-1}
  // Index of x_{k-j} in the state, j = 0 .. d+1.
  const auto xi = [](int j) { return j == 0 ? 0 : j + 1; };
  // f_k = cx * x_{k-d} + cp * x_{k-d-1}
  const double cx = -(stiffness + damping / p.period);
  const double cp = damping / p.period;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A(0, 0) = 1.0;
  A(0, 1) = z.phi;
  A(1, 1) = z.e;
  A(0, xi(d)) += z.gx * cx;
  A(0, xi(d + 1)) += z.gx * cp;
  A(1, xi(d)) += z.gv * cx;
  A(1, xi(d + 1)) += z.gv * cp;
  // Shift: x_{k+1-j} <- x_{k-(j-1)} for j = 1 .. d+1.
  for (int j = 1; j <= d + 1; ++j)
    A(xi(j), xi(j - 1)) = 1.0;
  return A;
}

double wallSpectralRadius(const OneDofPlant& p, double stiffness, double damping) {
  const Eigen::MatrixXd A = wallClosedLoopMatrix(p, stiffness, damping);
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(A, false);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

double exactMaxStiffness(const OneDofPlant& p, double damping, double k_min, double k_max,
                         int scan_points, double rel_tol) {
  const auto stable = [&](double k) { return wallSpectralRadius(p, k, damping) < 1.0; };
  const int n = scan_points < 2 ? 2 : scan_points;
  const double ratio = std::pow(k_max / k_min, 1.0 / (n - 1));
  // The last stable grid point followed by an unstable one, from the top down.
  double hi = k_max;
  if (stable(hi)) return k_max;
  double lo = 0.0;
  for (int i = n - 2; i >= 0; --i) {
    const double k = k_min * std::pow(ratio, i);
    if (stable(k)) {
      lo = k;
      break;
    }
    hi = k;
  }
  if (lo == 0.0) return 0.0;
  while (hi - lo > rel_tol * lo) {
    const double mid = std::sqrt(lo * hi);
    (stable(mid) ? lo : hi) = mid;
  }
  return lo;
}

double hulinMaxStiffness(const OneDofPlant& p, double damping) {
  return (p.damping + damping) / (p.period / 2.0 + p.delay_cycles * p.period);
}

}  // namespace hapticon::core
