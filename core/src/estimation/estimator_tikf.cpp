// SPDX-License-Identifier: MIT
// ti-kf: linear triple-integrator Kalman filter with biases (paper eq. 8, its ref. [12]), and
// kf-pll: a velocity Kalman filter with a phase-locked loop for acceleration (paper ref. [7]).
// Both are decoupled per joint (the model has no coupling), so each is 7 small filters.

#include <array>
#include <cmath>

#include "estimation/estimator_detail.hpp"

namespace hapticon::core::detail {
namespace {

void fillInnovation(EstimatorOutput& out, const Vec6& nu, const Vec6& s) {
  out.innovation = nu;
  out.innovation_cov = s.asDiagonal();
  out.has_innovation = true;
  out.nis = (nu.array().square() / s.array()).sum();
}

// ---------------------------------------------------------------- ti-kf

enum TiKfParam : std::size_t { kSigmaQ, kJerk, kBiasP0, kBiasRw };

std::vector<ParameterInfo> tiKfSchema(const DeviceNoise& n) {
  return {
      {"sigma_q", "rad", "measurement noise std of the joint encoders", n.sigma_q, 1e-8, 1.0, true,
       false},
      {"jerk_noise", "rad/s^2.5",
       "square root of the white-jerk PSD driving the triple integrator (larger: faster, "
       "noisier)",
       1.0e3, 1.0, 1.0e8, true, false},
      {"bias_p0", "rad",
       "initial std of the constant position bias b (y = q + b + v); 0 drops the bias state. "
       "With no input b is not observable apart from q: a nonzero value only splits the "
       "measured offset between q and b by the prior",
       0.0, 0.0, 1.0, false, true},
      {"bias_rw", "rad/s^0.5", "random-walk intensity of the bias (0: constant)", 0.0, 0.0, 1.0,
       false, false},
  };
}

class TiKf final : public EstimatorBase {
 public:
  TiKf(const DeviceModel& model, double rate_hz)
      : EstimatorBase("ti-kf", rate_hz, withSelfTune(tiKfSchema(deviceNoise(model)), {"sigma_q", "jerk_noise", "bias_rw"})) {}

 protected:
  void applyParameters() override {
    const double r = value(kSigmaQ) * value(kSigmaQ);
    const double qj = value(kJerk) * value(kJerk);
    const double qb = value(kBiasRw) * value(kBiasRw);
    const double p0b = value(kBiasP0) * value(kBiasP0);
    for (auto& f : filters_)
      f.configure(dt(), qj, r, qb, p0b);
  }
  void resetState(const Vec7& q0) override {
    for (int i = 0; i < kAllJoints; ++i)
      filters_[std::size_t(i)].reset(q0(i));
  }
  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    Vec6 nu, s;
    for (int i = 0; i < kAllJoints; ++i) {
      TripleIntegratorKf& f = filters_[std::size_t(i)];
      f.step(in.q_meas(i));
      out.q(i) = f.q();
      out.qd(i) = f.qd();
      out.qdd(i) = f.qdd();
      if (i < kModelJoints) {
        nu(i) = f.innovation();
        s(i) = f.innovationVar();
      }
    }
    fillInnovation(out, nu, s);
    out.has_tau_ext = false;
    out.valid = true;
  }
  bool covarianceHealthy(bool full) const override { return filtersHealthy(filters_, full); }

 public:
  CovarianceSummary covarianceSummary() const override { return summariseFilters(filters_); }

 private:
  std::array<TripleIntegratorKf, kAllJoints> filters_;
};

// ---------------------------------------------------------------- kf-pll

enum KfPllParam : std::size_t { kPSigmaQ, kAccNoise, kOmegaN, kZeta };

std::vector<ParameterInfo> kfPllSchema(const DeviceNoise& n) {
  return {
      {"sigma_q", "rad", "measurement noise std of the joint encoders", n.sigma_q, 1e-8, 1.0, true,
       false},
      {"accel_noise", "rad/s^1.5",
       "square root of the white-acceleration PSD of the constant-velocity KF", 3.0, 1e-3, 1e7,
       true, false},
      {"omega_n", "rad/s", "PLL natural frequency (K_p = 2 zeta omega_n, K_i = omega_n²)", 300.0,
       1.0, 1e5, true, false},
      {"zeta", "1", "PLL damping ratio", 1.0, 0.05, 10.0, true, false},
  };
}

class KfPll final : public EstimatorBase {
 public:
  KfPll(const DeviceModel& model, double rate_hz)
      : EstimatorBase("kf-pll", rate_hz, withSelfTune(kfPllSchema(deviceNoise(model)), {"sigma_q", "accel_noise", "omega_n"})) {}

 protected:
  void applyParameters() override {
    const double r = value(kPSigmaQ) * value(kPSigmaQ);
    const double qa = value(kAccNoise) * value(kAccNoise);
    for (auto& f : kf_)
      f.configure(dt(), qa, r);
    kp_ = 2.0 * value(kZeta) * value(kOmegaN);
    ki_ = value(kOmegaN) * value(kOmegaN);
  }
  void resetState(const Vec7& q0) override {
    for (int i = 0; i < kAllJoints; ++i)
      kf_[std::size_t(i)].reset(q0(i));
    vp_.setZero();
    ai_.setZero();
  }
  void doStep(const EstimatorInput& in, EstimatorOutput& out) override {
    const double t = dt();
    Vec6 nu, s;
    for (int i = 0; i < kAllJoints; ++i) {
      DoubleIntegratorKf& f = kf_[std::size_t(i)];
      f.step(in.q_meas(i));
      const double e = f.qd() - vp_(i);
      ai_(i) += t * ki_ * e;
      const double a = ai_(i) + kp_ * e;
      vp_(i) += t * a;
      out.q(i) = f.q();
      out.qd(i) = f.qd();
      out.qdd(i) = a;
      if (i < kModelJoints) {
        nu(i) = f.innovation();
        s(i) = f.innovationVar();
      }
    }
    fillInnovation(out, nu, s);
    out.has_tau_ext = false;
    out.valid = true;
  }
  bool covarianceHealthy(bool full) const override { return filtersHealthy(kf_, full); }

 public:
  CovarianceSummary covarianceSummary() const override { return summariseFilters(kf_); }

 private:
  std::array<DoubleIntegratorKf, kAllJoints> kf_;
  Vec7 vp_ = Vec7::Zero();
  Vec7 ai_ = Vec7::Zero();
  double kp_ = 0.0, ki_ = 0.0;
};

}  // namespace

std::unique_ptr<EstimatorBase> makeTiKf(const DeviceModel& model, double rate_hz) {
  return std::make_unique<TiKf>(model, rate_hz);
}
std::unique_ptr<EstimatorBase> makeKfPll(const DeviceModel& model, double rate_hz) {
  return std::make_unique<KfPll>(model, rate_hz);
}

}  // namespace hapticon::core::detail
