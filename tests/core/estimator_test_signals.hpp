// SPDX-License-Identifier: MIT
#pragma once
// Synthetic test data for the estimator tests, generated independently of the estimators:
// analytic joint trajectories with their closed-form derivatives, and a small rigid-body
// simulation (RK4 on core::forwardDynamics) with a known external torque and encoder noise.

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::test {

struct TruthSample {
  core::EstimatorInput in;
  core::Vec7 q = core::Vec7::Zero();
  core::Vec7 qd = core::Vec7::Zero();
  core::Vec7 qdd = core::Vec7::Zero();
  core::Vec6 tau_ext = core::Vec6::Zero();
};

// q_j(t) = c_j + a_j sin(w_j t + phi_j) on all 7 joints, optional Gaussian noise sigma [rad]
// and quantisation to lsb [rad] (0: none).
inline std::vector<TruthSample> sineSignals(double seconds, double rate_hz, double sigma,
                                            double lsb, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int n = int(std::lround(seconds * rate_hz));
  std::vector<TruthSample> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double t = k / rate_hz;
    TruthSample& s = out[std::size_t(k)];
    s.in.t = t;
    for (int j = 0; j < 7; ++j) {
      const double a = 0.2 + 0.05 * j, w = 2.0 * 3.14159265358979 * (0.7 + 0.3 * j), phi = 0.4 * j,
                   c = 0.1 - 0.02 * j;
      s.q(j) = c + a * std::sin(w * t + phi);
      s.qd(j) = a * w * std::cos(w * t + phi);
      s.qdd(j) = -a * w * w * std::sin(w * t + phi);
      double m = s.q(j) + sigma * noise(rng);
      if (lsb > 0) m = lsb * std::round(m / lsb);
      s.in.q_meas(j) = m;
    }
  }
  return out;
}

// Rigid-body simulation of joints 1-6 at rate_hz with `substeps` RK4 steps per sample: motor
// torques hold the device near q0 (gravity and spring compensation at the measured position plus
// a PD), the external torque tau_ext(t) [N·m] acts on the joints; measurement noise sigma [rad].
// The gripper follows a sine. Truth acceleration is the forward dynamics at the sample.
inline std::vector<TruthSample> simulatePlant(const core::DeviceModel& m, double seconds,
                                              double rate_hz, double sigma, unsigned seed,
                                              const std::function<core::Vec6(double)>& tau_ext,
                                              const core::Vec6& q_ref, int substeps = 4) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  core::DynamicsWorkspace ws;
  core::Vec6 q = q_ref, qd = core::Vec6::Zero();
  const double dt = 1.0 / rate_hz, h = dt / substeps;
  const int n = int(std::lround(seconds * rate_hz));
  std::vector<TruthSample> out(static_cast<std::size_t>(n));
  core::Vec6 qm = q;
  auto accel = [&](const core::Vec6& qq, const core::Vec6& vv, const core::Vec6& tau_m, double t) {
    core::Vec6 a;
    core::forwardDynamics(m, qq, vv, tau_m + tau_ext(t), ws, a);
    return a;
  };
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    for (int j = 0; j < 6; ++j)
      qm(j) = q(j) + sigma * noise(rng);
    // Controller at the measured position (zero-order hold over the sample).
    core::Vec6 g;
    core::computeGravity(m, qm, g);
    const core::Vec6 tau_m =
        g - core::springTorques(m, qm) - 0.5 * (qm - q_ref) - 0.01 * qd;  // PD on the truth rate
    TruthSample& s = out[std::size_t(k)];
    s.in.t = t;
    s.in.q_meas.head<6>() = qm;
    s.in.tau_m.head<6>() = tau_m;
    s.q.head<6>() = q;
    s.qd.head<6>() = qd;
    s.qdd.head<6>() = accel(q, qd, tau_m, t);
    s.tau_ext = tau_ext(t);
    const double wg = 2.0 * 3.14159265358979 * 1.3;
    s.q(6) = 0.2 + 0.1 * std::sin(wg * t);
    s.qd(6) = 0.1 * wg * std::cos(wg * t);
    s.qdd(6) = -0.1 * wg * wg * std::sin(wg * t);
    s.in.q_meas(6) = s.q(6) + sigma * noise(rng);
    for (int i = 0; i < substeps; ++i) {
      const double ti = t + i * h;
      const core::Vec6 k1q = qd, k1v = accel(q, qd, tau_m, ti);
      const core::Vec6 k2q = qd + 0.5 * h * k1v,
                       k2v = accel(q + 0.5 * h * k1q, k2q, tau_m, ti + h / 2);
      const core::Vec6 k3q = qd + 0.5 * h * k2v,
                       k3v = accel(q + 0.5 * h * k2q, k3q, tau_m, ti + h / 2);
      const core::Vec6 k4q = qd + h * k3v, k4v = accel(q + h * k3q, k4q, tau_m, ti + h);
      q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      qd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return out;
}

}  // namespace hapticon::test
