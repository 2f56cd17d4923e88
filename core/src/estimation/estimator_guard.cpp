// SPDX-License-Identifier: MIT
// The divergence guard every estimator runs in EstimatorBase::step (docs/estimators.md,
// "Divergence guard"): bounds on the output from what the device can do, the state covariance's
// health, and a run of far-too-large NIS. On a trip the filter restarts from the measurement.
// Real-time: no allocation (fixed-size Eigen only), no lock, no I/O, no exceptions.

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "estimation/estimator_detail.hpp"
#include "estimation/model_based_estimator.hpp"

namespace hapticon::core {

const char* toString(RestartReason reason) {
  switch (reason) {
    case RestartReason::None:
      return "none";
    case RestartReason::NonFinite:
      return "non-finite";
    case RestartReason::Velocity:
      return "velocity";
    case RestartReason::Acceleration:
      return "acceleration";
    case RestartReason::ExternalTorque:
      return "external-torque";
    case RestartReason::Position:
      return "position";
    case RestartReason::Covariance:
      return "covariance";
    case RestartReason::Innovation:
      return "innovation";
  }
  return "unknown";
}

namespace detail {

namespace {

// The description has no joint speed limit; the reference is the engine supervisor's default
// (SafetyLimits::velocity_limit, 30 rad/s), and the guard trips at 10 times it. 4 times (120
// rad/s) would sit inside the noise of a stable filter: on the paper scenario (sigma = 0.1 rad)
// fd-lpf reaches 113 rad/s and the encoder-level defaults of nmkf 176 rad/s, where the truth
// never exceeds 17 rad/s.
constexpr double kSpeedReference = 30.0;  // [rad/s]
constexpr double kSpeedFactor = 10.0;
// tau_ext beyond 20 times the joint's torque limit: the paper scenario's eq. (7) wrench puts
// 8.7 times the limit on joint 5 (2.6 N·m against 0.3).
constexpr double kTauExtFactor = 20.0;
// qdd beyond 4 times the largest torque (limit plus the tau_ext bound) over the smallest
// inertia: B = B_links + J_m I with B_links positive semi-definite, so lambda_min(B) >= J_m.
constexpr double kAccelerationFactor = 4.0;
// |q_hat - q_meas| beyond the joint's range of travel (at least 1 rad).
constexpr double kMinResidual = 1.0;  // [rad]
// NIS beyond 100 times its dimension for 200 valid samples in a row.
constexpr double kNisFactor = 100.0;
constexpr int kNisSamples = 200;
constexpr int kFullCheckPeriod = 64;
constexpr double kCorrelationTolerance = 1e-9;

}  // namespace

GuardLimits guardLimits(const DeviceModel& model) {
  GuardLimits g;
  g.qd_max.setConstant(kSpeedFactor * kSpeedReference);
  for (int j = 0; j < kAllJoints; ++j) {
    const double tau_lim = model.motors.torque_limit(j);
    const double tau_ext = kTauExtFactor * tau_lim;
    if (j < kModelJoints) g.tau_ext_max(j) = tau_ext;
    const double inertia =
        j < kModelJoints ? model.inertia.motor_inertia : model.inertia.gripper_inertia;
    g.qdd_max(j) =
        inertia > 0.0 ? kAccelerationFactor * (tau_lim + tau_ext) / inertia : GuardLimits::kInf;
    g.q_residual_max(j) = std::max(kMinResidual, model.limits.upper(j) - model.limits.lower(j));
  }
  g.nis_max = kNisFactor * kModelJoints;
  g.nis_samples = kNisSamples;
  g.full_check_period = kFullCheckPeriod;
  return g;
}

RestartReason EstimatorBase::checkGuard(const EstimatorInput& in, const EstimatorOutput& out) {
  if (!out.q.allFinite() || !out.qd.allFinite() || !out.qdd.allFinite() ||
      (out.has_tau_ext && !out.tau_ext.allFinite())) {
    return RestartReason::NonFinite;
  }
  // Comparisons written so that they are false for in-range values only (no NaN left here).
  if (((out.q - in.q_meas).cwiseAbs().array() > guard_.q_residual_max.array()).any()) {
    return RestartReason::Position;
  }
  if ((out.qd.cwiseAbs().array() > guard_.qd_max.array()).any()) return RestartReason::Velocity;
  if ((out.qdd.cwiseAbs().array() > guard_.qdd_max.array()).any()) {
    return RestartReason::Acceleration;
  }
  if (out.has_tau_ext && (out.tau_ext.cwiseAbs().array() > guard_.tau_ext_max.array()).any()) {
    return RestartReason::ExternalTorque;
  }
  const bool full = ++since_full_check_ >= guard_.full_check_period;
  if (full) since_full_check_ = 0;
  if (!covarianceHealthy(full)) return RestartReason::Covariance;
  if (out.has_innovation && out.valid) {
    nis_run_ = out.nis > guard_.nis_max || !std::isfinite(out.nis) ? nis_run_ + 1 : 0;
    if (nis_run_ >= guard_.nis_samples) return RestartReason::Innovation;
  }
  return RestartReason::None;
}

void EstimatorBase::restartFromMeasurement(const EstimatorInput& in, RestartReason why,
                                           EstimatorOutput& out) {
  resetState(in.q_meas);
  nis_run_ = 0;
  since_full_check_ = 0;
  ++restarts_;
  last_restart_ = why;
  out.q = in.q_meas;
  out.qd.setZero();
  out.qdd.setZero();
  out.tau_ext.setZero();
  out.innovation.setZero();
  out.nis = 0.0;
  out.valid = false;
  out.restarted = true;
}

template <int N>
bool covarianceHealthy(const Eigen::Matrix<double, N, N>& p, bool full) {
  for (int i = 0; i < N; ++i) {
    const double d = p(i, i);
    if (!(d >= 0.0) || !(d < std::numeric_limits<double>::infinity())) return false;
  }
  if (!full) return true;
  Eigen::Matrix<double, N, 1> s;
  for (int i = 0; i < N; ++i)
    s(i) = p(i, i) > 0.0 ? 1.0 / std::sqrt(p(i, i)) : 0.0;
  Eigen::Matrix<double, N, N> c = s.asDiagonal() * p * s.asDiagonal();
  if (!c.allFinite()) return false;
  for (int i = 0; i < N; ++i) {
    if (p(i, i) == 0.0) {  // a dropped state: its row and column must be zero
      if (p.row(i).cwiseAbs().maxCoeff() != 0.0 || p.col(i).cwiseAbs().maxCoeff() != 0.0) {
        return false;
      }
      c(i, i) = 1.0;
    }
    for (int j = i + 1; j < N; ++j) {
      if (std::abs(c(i, j) - c(j, i)) > kCorrelationTolerance) return false;
    }
  }
  c.diagonal().array() += kCorrelationTolerance;
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(c);
  return llt.info() == Eigen::Success;
}

CovarianceSummary startCovarianceSummary() {
  CovarianceSummary s;
  s.applicable = true;
  s.min_eigenvalue = std::numeric_limits<double>::infinity();
  s.min_correlation_eigenvalue = std::numeric_limits<double>::infinity();
  s.max_asymmetry = 0.0;
  return s;
}

template <int N>
void accumulateCovarianceSummary(const Eigen::Matrix<double, N, N>& p, CovarianceSummary& s) {
  using Mat = Eigen::Matrix<double, N, N>;
  if (!p.allFinite()) {
    s.min_eigenvalue = s.min_correlation_eigenvalue = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  Mat raw = p, c;
  const double big = p.diagonal().maxCoeff();
  Eigen::Matrix<double, N, 1> d;
  for (int i = 0; i < N; ++i)
    d(i) = p(i, i) > 0.0 ? 1.0 / std::sqrt(p(i, i)) : 0.0;
  c = d.asDiagonal() * p * d.asDiagonal();
  for (int i = 0; i < N; ++i) {
    if (p(i, i) == 0.0 && p.row(i).cwiseAbs().maxCoeff() == 0.0) {  // dropped: leave it out
      raw(i, i) = big;
      c(i, i) = 1.0;
    }
    for (int j = i + 1; j < N; ++j)
      s.max_asymmetry = std::max(s.max_asymmetry, std::abs(c(i, j) - c(j, i)));
  }
  const Eigen::SelfAdjointEigenSolver<Mat> er(raw, Eigen::EigenvaluesOnly);
  const Eigen::SelfAdjointEigenSolver<Mat> ec(c, Eigen::EigenvaluesOnly);
  s.min_eigenvalue = std::min(s.min_eigenvalue, er.eigenvalues().minCoeff());
  s.min_correlation_eigenvalue =
      std::min(s.min_correlation_eigenvalue, ec.eigenvalues().minCoeff());
}

template bool covarianceHealthy<2>(const Eigen::Matrix<double, 2, 2>&, bool);
template bool covarianceHealthy<4>(const Eigen::Matrix<double, 4, 4>&, bool);
template bool covarianceHealthy<18>(const Eigen::Matrix<double, 18, 18>&, bool);
template void accumulateCovarianceSummary<2>(const Eigen::Matrix<double, 2, 2>&,
                                             CovarianceSummary&);
template void accumulateCovarianceSummary<4>(const Eigen::Matrix<double, 4, 4>&,
                                             CovarianceSummary&);
template void accumulateCovarianceSummary<18>(const Eigen::Matrix<double, 18, 18>&,
                                              CovarianceSummary&);

// ---------------------------------------------------------------- the model-based filters

bool ModelBasedEstimator::covarianceHealthy(bool full) const {
  return detail::covarianceHealthy(p_, full) &&
         detail::covarianceHealthy(gripper_.covariance(), full);
}

CovarianceSummary ModelBasedEstimator::covarianceSummary() const {
  CovarianceSummary s = startCovarianceSummary();
  accumulateCovarianceSummary(p_, s);
  accumulateCovarianceSummary(gripper_.covariance(), s);
  return s;
}

}  // namespace detail
}  // namespace hapticon::core
