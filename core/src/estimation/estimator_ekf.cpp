// SPDX-License-Identifier: MIT
// ekf: extended Kalman filter on the nmkf's rigid-body model (docs/estimators.md, "ekf"), to
// test the paper's "no linearisation" claim: the same state [q, qd, tau_ext], the same noise
// model and Joseph update, but the dynamics evaluated at the estimated state and linearised in
// it, including the derivatives of B^-1(q)(tau_m + tau_s(q) - G(q) - C(q, qd) qd + tau_ext)
// with respect to q and qd (forward differences, one dynamics evaluation per joint and
// variable).

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "estimation/model_based_estimator.hpp"
#include "hapticon/core/estimation/nmkf_model.hpp"

namespace hapticon::core::detail {
namespace {

enum EkfParam : std::size_t {
  kSigmaQ,
  kTauExtRw,
  kTorqueNoise,
  kCoriolis,
  kTauExtP0,
  kFdStep,
  kGripperJerk,
};

std::vector<ParameterInfo> ekfSchema(const DeviceNoise& n) {
  return {
      {"sigma_q", "rad", "measurement noise std of the joint encoders (V = sigma_q² I)", n.sigma_q,
       1e-8, 1.0, true, false},
      {"tau_ext_rw", "N·m/s^0.5", "random-walk intensity of tau_ext (every joint), as nmkf's",
       n.tau_scale / std::sqrt(0.3), 1e-9, 1e4, true, false},
      {"torque_noise", "N·m·s^0.5", "white input-torque noise (every joint), as nmkf's",
       1e-3 * n.tau_scale, 1e-12, 1e2, true, false},
      {"coriolis", "0/1", "1: include C(q, qd) qd in the model and its qd-derivative", 1.0, 0.0,
       1.0, false, false},
      {"tau_ext_p0", "N·m", "initial std of tau_ext after a reset", n.tau_scale, 1e-6, 1e3, true,
       true},
      {"fd_step", "rad", "forward-difference step of the Jacobian in q (and in qd, in rad/s)", 1e-6,
       1e-9, 1e-2, true, false},
      gripperJerkParameter(n),
  };
}

class Ekf final : public ModelBasedEstimator {
 public:
  Ekf(const DeviceModel& model, double rate_hz)
      : ModelBasedEstimator("ekf", rate_hz, withSelfTune(ekfSchema(deviceNoise(model)), {"sigma_q", "tau_ext_rw", "torque_noise", "gripper_jerk"}), model) {}

 protected:
  void applyFilterParameters() override { h_ = value(kFdStep); }

  // a = B^-1(q) (tau_m + tau_s - G - C qd + tau) at (q, qd); B^-1 into binv when asked.
  bool acceleration(const Vec6& q, const Vec6& qd, const Vec6& tau_m, const Vec6& tau, Vec6& a,
                    Mat6* binv) {
    if (!evaluateDynamics(q, qd)) return false;
    const Vec6 rhs = knownTorque(tau_m) + tau;
    a = ws_.llt.solve(rhs);
    if (binv != nullptr) *binv = ws_.llt.solve(Mat6::Identity());
    return a.allFinite();
  }

  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    Update update = correct(in);
    const Vec6 q = x_.head<6>(), qd = x_.segment<6>(6), tau = x_.tail<6>();
    const Vec6 tau_m = in.tau_m.head<6>();
    Vec6 a;
    if (acceleration(q, qd, tau_m, tau, a, &binv_)) {
      // Jacobians of a in q and qd by forward differences.
      bool jac_ok = true;
      for (int j = 0; j < kModelJoints && jac_ok; ++j) {
        Vec6 qp = q, ap;
        qp(j) += h_;
        jac_ok = acceleration(qp, qd, tau_m, tau, ap, nullptr);
        a_q_.col(j) = (ap - a) / h_;
      }
      a_qd_.setZero();
      for (int j = 0; j < kModelJoints && jac_ok && coriolis_; ++j) {
        Vec6 vp = qd, ap;
        vp(j) += h_;
        jac_ok = acceleration(q, vp, tau_m, tau, ap, nullptr);
        a_qd_.col(j) = (ap - a) / h_;
      }
      if (jac_ok) {
        a_ = a;
        have_model_ = true;
      } else {
        update.valid = false;
      }
    } else {
      update.valid = false;
    }
    if (!have_model_) {
      out.valid = false;
      return;
    }
    // (!update.valid: the last good linearisation and acceleration are kept, the output marked
    // invalid.)

    emit(in, a_, update, out);

    // Predict: x- = f(x+) with f the same step as nmkf's (q + T qd + T²/2 a, qd + T a, tau),
    // F = df/dx at x+ (the EKF's linearisation), P- = F P F^T + Qd.
    const double t = dt(), h2 = 0.5 * t * t;
    x_.head<6>() += t * qd + h2 * a_;
    x_.segment<6>(6) += t * a_;
    f_.setIdentity();
    f_.block<6, 6>(0, 0) += h2 * a_q_;
    f_.block<6, 6>(0, 6) = t * Mat6::Identity() + h2 * a_qd_;
    f_.block<6, 6>(0, 12) = h2 * binv_;
    f_.block<6, 6>(6, 0) = t * a_q_;
    f_.block<6, 6>(6, 6) += t * a_qd_;
    f_.block<6, 6>(6, 12) = t * binv_;
    nmkfProcessNoise(binv_, t, w_psd_, tau_psd_, qd_);
    fp_.noalias() = f_ * p_;
    p_.noalias() = fp_ * f_.transpose();
    p_ += qd_;
    p_ = 0.5 * (p_ + p_.transpose()).eval();
    if (diverged()) restart(in, out);  // diverged: restart from the measurement
  }

 private:
  double h_ = 1e-6;
  Mat18 f_ = Mat18::Identity(), fp_ = Mat18::Zero();
  Mat6 a_q_ = Mat6::Zero(), a_qd_ = Mat6::Zero();
  Vec6 a_ = Vec6::Zero();
};

}  // namespace

std::unique_ptr<EstimatorBase> makeEkf(const DeviceModel& model, double rate_hz) {
  return std::make_unique<Ekf>(model, rate_hz);
}

}  // namespace hapticon::core::detail
