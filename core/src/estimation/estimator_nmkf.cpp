// SPDX-License-Identifier: MIT
// nmkf: the paper's nonlinear model-based Kalman filter (docs/estimation.md, docs/estimators.md).

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "estimation/model_based_estimator.hpp"
#include "hapticon/core/estimation/nmkf_model.hpp"

namespace hapticon::core {

void nmkfProcessNoise(const Mat6& binv, double dt, const Vec6& w_psd, const Vec6& tau_psd,
                      Mat18& qd) {
  const double t = dt, t2 = dt * dt, t3 = t2 * dt, t4 = t3 * dt, t5 = t4 * dt;
  Mat6 mw = binv * w_psd.asDiagonal() * binv;
  Mat6 mq = binv * tau_psd.asDiagonal() * binv;
  mw = 0.5 * (mw + mw.transpose()).eval();  // exactly symmetric, whatever the rounding
  mq = 0.5 * (mq + mq.transpose()).eval();
  const Mat6 mqt = binv * tau_psd.asDiagonal();  // M Q_tau
  qd.block<6, 6>(0, 0) = (t3 / 3.0) * mw + (t5 / 20.0) * mq;
  qd.block<6, 6>(0, 6) = (t2 / 2.0) * mw + (t4 / 8.0) * mq;
  qd.block<6, 6>(6, 6) = t * mw + (t3 / 3.0) * mq;
  qd.block<6, 6>(0, 12) = (t3 / 6.0) * mqt;
  qd.block<6, 6>(6, 12) = (t2 / 2.0) * mqt;
  qd.block<6, 6>(12, 12) = (t * tau_psd).asDiagonal();
  qd.block<6, 6>(6, 0) = qd.block<6, 6>(0, 6).transpose();
  qd.block<6, 6>(12, 0) = qd.block<6, 6>(0, 12).transpose();
  qd.block<6, 6>(12, 6) = qd.block<6, 6>(6, 12).transpose();
}

void nmkfDiscretise(const Mat6& binv, double dt, const Vec6& w_psd, const Vec6& tau_psd,
                    NmkfDiscrete& out) {
  const Mat6 eye = Mat6::Identity();
  out.phi.setIdentity();
  out.phi.block<6, 6>(0, 6) = dt * eye;
  out.phi.block<6, 6>(0, 12) = (0.5 * dt * dt) * binv;
  out.phi.block<6, 6>(6, 12) = dt * binv;
  out.gamma.setZero();
  out.gamma.block<6, 6>(0, 0) = (0.5 * dt * dt) * binv;
  out.gamma.block<6, 6>(6, 0) = dt * binv;
  nmkfProcessNoise(binv, dt, w_psd, tau_psd, out.qd);
}

void nmkfPredictCovariance(const Mat6& binv, double dt, const Mat18& qd, Mat18& p) {
  const double h = 0.5 * dt * dt;
  // R = Phi P (block rows 0, 1; row 2 is unchanged).
  Eigen::Matrix<double, 6, 18> r0, r1;
  const Eigen::Matrix<double, 6, 18> mp2 = binv * p.middleRows<6>(12);
  r0 = p.middleRows<6>(0) + dt * p.middleRows<6>(6) + h * mp2;
  r1 = p.middleRows<6>(6) + dt * mp2;
  p.middleRows<6>(0) = r0;
  p.middleRows<6>(6) = r1;
  // P- = R Phi^T (block columns 0, 1; column 2 unchanged).
  const Eigen::Matrix<double, 18, 6> rm = p.middleCols<6>(12) * binv.transpose();
  const Eigen::Matrix<double, 18, 6> c0 = p.middleCols<6>(0) + dt * p.middleCols<6>(6) + h * rm;
  const Eigen::Matrix<double, 18, 6> c1 = p.middleCols<6>(6) + dt * rm;
  p.middleCols<6>(0) = c0;
  p.middleCols<6>(6) = c1;
  p += qd;
  p = 0.5 * (p + p.transpose()).eval();
}

double nmkfCorrect(const Vec6& y, double r, Vec18& x, Mat18& p, Vec6& innovation, Mat6& s) {
  s = p.topLeftCorner<6, 6>();
  s.diagonal().array() += r;
  innovation = y - x.head<6>();
  const Eigen::LLT<Mat6> llt(s);
  if (llt.info() != Eigen::Success) return -1.0;
  // K = P Z^T S^-1 = P(:, 0:6) S^-1  (18x6)
  const Mat18x6 k = llt.solve(p.leftCols<6>().transpose()).transpose();
  const double nis = innovation.dot(llt.solve(innovation));
  x += k * innovation;
  // Joseph form (I - K Z) P (I - K Z)^T + r K K^T, grouped as L - (L(:, 0:6) - r K) K^T with
  // L = (I - K Z) P = P - K P(0:6, :): the same expression with one 18x6x18 product fewer.
  Mat18 l = p;
  l.noalias() -= k * p.topRows<6>();
  const Mat18x6 g = l.leftCols<6>() - r * k;
  p = l;
  p.noalias() -= g * k.transpose();
  p = 0.5 * (p + p.transpose()).eval();
  return nis;
}

namespace detail {
namespace {

enum NmkfParam : std::size_t {
  kSigmaQ,
  kTauExtRw,
  kTorqueNoise,
  kFilteredPositions,
  kCoriolis,
  kTauExtP0,
  kGripperJerk,
  kTauExtRwJ1,  // .. kTauExtRwJ1 + 5: per-joint multipliers of tau_ext_rw
};

std::vector<ParameterInfo> nmkfSchema(const DeviceNoise& n) {
  std::vector<ParameterInfo> s{
      {"sigma_q", "rad", "measurement noise std of the joint encoders (V = sigma_q² I)", n.sigma_q,
       1e-8, 1.0, true, false},
      {"tau_ext_rw", "N·m/s^0.5",
       "random-walk intensity of tau_ext (every joint), square root of the PSD of its rate: how "
       "fast the estimated external torque may move. Default: the device's mean torque limit "
       "per sqrt(0.3 s)",
       n.tau_scale / std::sqrt(0.3), 1e-9, 1e4, true, false},
      {"torque_noise", "N·m·s^0.5",
       "white input-torque noise (model uncertainty, every joint), square root of its PSD",
       1e-3 * n.tau_scale, 1e-12, 1e2, true, false},
      {"filtered_positions", "0/1",
       "1: B, C, G, tau_s at the filtered positions; 0: at the measured ones (the paper's "
       "choice)",
       0.0, 0.0, 1.0, false, false},
      {"coriolis", "0/1", "1: include C(q, qd_hat) qd_hat in the input and in eq. (6)", 1.0, 0.0,
       1.0, false, false},
      {"tau_ext_p0", "N·m", "initial std of tau_ext after a reset", n.tau_scale, 1e-6, 1e3, true,
       true},
      gripperJerkParameter(n),
  };
  for (int j = 1; j <= kModelJoints; ++j) {
    s.push_back({"tau_ext_rw_j" + std::to_string(j), "1",
                 "multiplier of tau_ext_rw on joint " + std::to_string(j) +
                     " (the joints see very different external torques; auto-tune sets it)",
                 1.0, 1e-3, 1e3, true, false});
  }
  return s;
}

class Nmkf final : public ModelBasedEstimator {
 public:
  Nmkf(const DeviceModel& model, double rate_hz)
      : ModelBasedEstimator(
            "nmkf", rate_hz,
            withSelfTune(nmkfSchema(deviceNoise(model)), {"sigma_q", "tau_ext_rw", "torque_noise",
                                                          "gripper_jerk", "filtered_positions"}),
            model) {}

 protected:
  void applyFilterParameters() override { filtered_ = value(kFilteredPositions) > 0.5; }

  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    Update update = correct(in);
    const Vec6 q_model = filtered_ ? Vec6(x_.head<6>()) : Vec6(in.q_meas.head<6>());
    const Vec6 qd_hat = x_.segment<6>(6);
    if (evaluateDynamics(q_model, qd_hat)) {
      binv_ = ws_.llt.solve(Mat6::Identity());
      u_rest_ = knownTorque(in.tau_m.head<6>());
      have_model_ = true;
    } else {
      update.valid = false;
    }
    if (!have_model_) {  // no valid configuration seen yet: hold the state, report invalid
      out.valid = false;
      return;
    }
    // Eq. (6): qdd = B^-1 (tau_m + tau_s + tau_ext - G - C qd).
    const Vec6 qdd = binv_ * (u_rest_ + x_.tail<6>());
    emit(in, qdd, update, out);

    // Predict to the next sample, tau_m held over the step (zero-order hold):
    // X- = Phi X+ + Gamma u, whose velocity increment is exactly T qdd.
    const double t = dt();
    x_.head<6>() += t * qd_hat + (0.5 * t * t) * qdd;
    x_.segment<6>(6) += t * qdd;
    nmkfProcessNoise(binv_, t, w_psd_, tau_psd_, qd_);
    nmkfPredictCovariance(binv_, t, qd_, p_);
    // A diverged filter (e.g. a constant tau_ext that cannot follow the load, and C(q, qd) qd
    // growing with the runaway velocity) restarts from the measurement instead of emitting NaN.
    if (diverged() || !qdd.allFinite()) restart(in, out);
  }

 private:
  bool filtered_ = false;
  Vec6 u_rest_ = Vec6::Zero();
};

}  // namespace

std::unique_ptr<EstimatorBase> makeNmkf(const DeviceModel& model, double rate_hz) {
  return std::make_unique<Nmkf>(model, rate_hz);
}

}  // namespace detail
}  // namespace hapticon::core
