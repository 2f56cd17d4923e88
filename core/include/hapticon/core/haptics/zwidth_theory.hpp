// SPDX-License-Identifier: MIT
#pragma once
// The exact discrete-time stability boundary of a sampled virtual wall on a 1-DoF linear plant
// (docs/haptics.md, "Z-width"), the reference the Z-width bench is checked against.
//
// Plant: m x'' + b x' = f, f held over each period T (zero-order hold). Wall, always in contact
// (the linear analysis): the force applied over [t_k, t_k+1) is computed from the sample d
// cycles before, f_k = -K x_{k-d} - B (x_{k-d} - x_{k-d-1}) / T (backward-difference velocity).
// The closed loop is linear in (x_k, v_k, x_{k-1}, ..., x_{k-d-1}); the wall is stable iff every
// eigenvalue of its transition matrix lies inside the unit circle.
//
// Threads: pure functions; they allocate (Eigen's EigenSolver on a dynamic matrix), so they
// are not for the real-time path.

#include <Eigen/Core>

namespace hapticon::core {

struct OneDofPlant {
  double mass = 0.2;     // m [kg]
  double damping = 0.0;  // b [N·s/m], physical damping at the handle
  double period = 1e-3;  // T [s]
  int delay_cycles = 0;  // d, whole cycles of compute/transport delay (0..16)
};

// nullptr when the plant is usable (m > 0, b >= 0, T > 0, 0 <= d <= 16, all finite), else the
// reason.
const char* validate(const OneDofPlant& p);

// The closed loop's transition matrix (size 3 + d) for wall stiffness K [N/m] and virtual
// damping B [N·s/m], from the exact ZOH discretisation of the plant.
Eigen::MatrixXd wallClosedLoopMatrix(const OneDofPlant& p, double stiffness, double damping);

// The spectral radius of that matrix (Eigen::EigenSolver).
double wallSpectralRadius(const OneDofPlant& p, double stiffness, double damping);

// The largest K in (k_min, k_max] for which the loop is stable at damping B, to a relative
// tolerance `rel_tol`: a log scan of `scan_points` from k_min up, then bisection on the last
// stable-to-unstable crossing. Returns 0 when no scanned K is stable, k_max when all are.
double exactMaxStiffness(const OneDofPlant& p, double damping, double k_min = 1.0,
                         double k_max = 1e7, int scan_points = 200, double rel_tol = 1e-6);

// Hulin, Albu-Schäffer and Hirzinger (IEEE TCST 2014), linear approximation of the boundary:
// K_max ≈ (b + B) / (T/2 + t_d), t_d = d·T. Good for a small physical damping and a damping B
// well below its own limit (about m/(T/2 + t_d)); see docs/haptics.md.
double hulinMaxStiffness(const OneDofPlant& p, double damping);

}  // namespace hapticon::core
