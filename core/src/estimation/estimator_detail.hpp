// SPDX-License-Identifier: MIT
#pragma once
// Internals shared by the estimators (core/src/estimator_*.cpp): the parameter table every
// estimator keeps apart from its state, the per-joint triple-integrator Kalman filter (ti-kf's
// building block and the gripper filter of the model-based estimators), a 2nd-order Butterworth
// section, and the factories of the individual estimators.
//
// Threads: as Estimator (one owning thread).

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core::detail {

class SelfTuner;
// The divergence guard's bounds (docs/estimators.md, "Divergence guard"; guardLimits() derives
// them from a description). A default-constructed one never trips on the state, only on a
// non-finite output.
struct GuardLimits {
  Vec7 qd_max = Vec7::Constant(kInf);          // |qd_hat| [rad/s]
  Vec7 qdd_max = Vec7::Constant(kInf);         // |qdd_hat| [rad/s²]
  Vec7 q_residual_max = Vec7::Constant(kInf);  // |q_hat - q_meas| [rad]
  Vec6 tau_ext_max = Vec6::Constant(kInf);     // |tau_ext_hat| [N·m]
  double nis_max = kInf;                       // NIS above this ...
  int nis_samples = 200;                       // ... for this many valid samples in a row
  int full_check_period = 64;                  // steps between full covariance checks
  static constexpr double kInf = 1e300;
};
// The bounds for `model` (the factory gives every estimator these).
GuardLimits guardLimits(const DeviceModel& model);

// Parameter table plus the bookkeeping of setParameter/reset that every estimator shares:
// validation lives here once; subclasses implement applyParameters() (recompute derived
// constants, never allocate) and resetState(). step() also runs the divergence guard on what
// doStep() produced: on a trip it restarts the filter from the measurement (resetState) and
// reports the step invalid, at rest.
class EstimatorBase : public Estimator {
 public:
  EstimatorBase(std::string name, double rate_hz, std::vector<ParameterInfo> schema);
  ~EstimatorBase() override;

  std::string_view name() const final { return name_; }
  const std::vector<ParameterInfo>& parameters() const final { return schema_; }
  double parameterAt(std::size_t index) const noexcept final;
  bool setParameterAt(std::size_t index, double value) noexcept final;
  void reset(const Vec7& q0) final;
  void step(const EstimatorInput& in, EstimatorOutput& out) final;
  void setGuardLimits(const GuardLimits& limits) { guard_ = limits; }
  const GuardLimits& guard() const { return guard_; }

  bool pinnedAt(std::size_t index) const noexcept final;
  void releaseParameterAt(std::size_t index) noexcept final;
  void holdAdaptation(bool hold) final { held_ = hold; }
  SelfTuneStatus selfTuneStatus() const final;
  void setAsyncTuning(bool async) final;
  bool runPendingTune() final;
  // core::tuneOn (offline_tune.hpp).
  bool tuneOn(std::span<const EstimatorInput> samples);
  // The factory, for an estimator whose schema has `adapt`: creates its self-tuner.
  void enableSelfTune(const DeviceModel& model);

 protected:
  // Value of parameter number i (index in the schema).
  double value(std::size_t i) const { return values_[i]; }
  double dt() const { return dt_; }
  double rateHz() const { return rate_hz_; }
  // Called after construction (by the factory) and after every parameter change.
  virtual void applyParameters() = 0;
  virtual void resetState(const Vec7& q0) = 0;
  virtual void doStep(const EstimatorInput& in, EstimatorOutput& out) = 0;
  // Real-time: the state covariance(s) are finite with a non-negative diagonal and, when `full`,
  // symmetric positive definite to rounding (covarianceHealthy below). Without a covariance:
  // true.
  virtual bool covarianceHealthy(bool full) const {
    (void)full;
    return true;
  }
  // A filter that restarted itself within doStep (e.g. on a non-finite state) says why; the
  // guard then counts it and reports the step as a restart.
  void noteRestart(RestartReason why) { pending_restart_ = why; }

 public:
  // Two-phase construction: the factory calls this once the subclass is complete.
  void initialise() { applyParameters(); }

 private:
  // The first bound `out` breaks (estimator_guard.cpp), None when it is within all of them.
  RestartReason checkGuard(const EstimatorInput& in, const EstimatorOutput& out);
  void restartFromMeasurement(const EstimatorInput& in, RestartReason why, EstimatorOutput& out);

  GuardLimits guard_;
  RestartReason pending_restart_ = RestartReason::None;
  RestartReason last_restart_ = RestartReason::None;
  std::uint32_t restarts_ = 0;
  int nis_run_ = 0;  // consecutive valid samples with NIS > nis_max
  int since_full_check_ = 0;

  std::string name_;
  double rate_hz_;
  double dt_;
  std::vector<ParameterInfo> schema_;
  std::vector<double> values_;
  std::vector<char> pinned_;  // per schema entry: set explicitly, not adapted
  std::size_t adapt_index_;   // of `adapt` in the schema, or schema size
  bool held_ = false;
  std::unique_ptr<SelfTuner> tuner_;
  bool started_ = false;
  Vec7 q_last_ = Vec7::Zero();
};

// Defaults derived from a device description (docs/estimators.md, "Defaults").
struct DeviceNoise {
  double lsb = 0.0;          // encoder resolution 2 pi / 2^bits [rad]
  double sigma_quant = 0.0;  // LSB / sqrt(12) [rad]
  double accuracy = 0.0;     // bounded accuracy error (half-width) [rad]
  double sigma_q = 0.0;      // measurement std the filters assume [rad]
  double tau_scale = 0.0;    // typical torque scale: mean of joints 1-6 torque limits [N·m]
  double b_min = 0.0;        // smallest rotor + link inertia on the diagonal, rough [kg·m²]
};
DeviceNoise deviceNoise(const DeviceModel& model);

// Covariance checks shared by the Kalman filters (estimator_guard.cpp; instantiated for 2, 4
// and 18 states). Healthy: every diagonal entry finite and >= 0 (0 only for a dropped state,
// whose row must then be zero) and, when `full`, the correlation matrix (P scaled to a unit
// diagonal) symmetric to 1e-9 and positive definite to within 1e-9 (a Cholesky factorisation
// of it plus 1e-9 I): scale-free, so the 16 decades between a filter's position and
// external-torque variances do not matter, and rounding-level negative eigenvalues do not trip.
template <int N>
bool covarianceHealthy(const Eigen::Matrix<double, N, N>& p, bool full);
// Folds P into a summary (min eigenvalues, asymmetry); start from startCovarianceSummary().
template <int N>
void accumulateCovarianceSummary(const Eigen::Matrix<double, N, N>& p, CovarianceSummary& s);
CovarianceSummary startCovarianceSummary();
// The same over an array of per-joint filters with covariance().
template <class Filters>
bool filtersHealthy(const Filters& filters, bool full) {
  for (const auto& f : filters) {
    if (!covarianceHealthy(f.covariance(), full)) return false;
  }
  return true;
}
template <class Filters>
CovarianceSummary summariseFilters(const Filters& filters) {
  CovarianceSummary s = startCovarianceSummary();
  for (const auto& f : filters)
    accumulateCovarianceSummary(f.covariance(), s);
  return s;
}

// Per-joint Kalman filter on a triple integrator with an optional constant position bias:
// x = [q, qd, qdd, b], y = q + b + v. Internally the state is scaled by the sample time,
// x_s = [q, T qd, T² qdd, b] (all in rad), so that Phi, Q and P are well conditioned: the
// discrete white-jerk covariance has entries from T⁵/20 to T, which at 1 kHz span 16 decades
// in unscaled form.
//   q_jerk: white-jerk power spectral density [rad²/s⁵]; r: measurement variance [rad²];
//   q_bias: bias random-walk intensity [rad²/s]; p0_bias: initial bias variance [rad²]
//   (0 and 0: the bias state stays exactly zero and the filter is the 3-state one).
class TripleIntegratorKf {
 public:
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  using Mat4 = Eigen::Matrix<double, 4, 4>;

  void configure(double dt, double q_jerk, double r, double q_bias, double p0_bias);
  void reset(double q0);
  // One sample y [rad]; returns after the correction.
  void step(double y);
  double q() const { return x_(0); }
  double qd() const { return x_(1) / dt_; }
  double qdd() const { return x_(2) / (dt_ * dt_); }
  double bias() const { return x_(3); }
  double innovation() const { return innovation_; }
  double innovationVar() const { return s_; }
  const Mat4& covariance() const { return p_; }  // of the scaled state [rad²]

 private:
  double dt_ = 1e-3;
  double r_ = 1e-10;
  double p0_bias_ = 0.0;
  double q_jerk_ = 0.0;
  Mat4 phi_ = Mat4::Identity();
  Mat4 qd_ = Mat4::Zero();
  Vec4 x_ = Vec4::Zero();
  Mat4 p_ = Mat4::Identity();
  double innovation_ = 0.0;
  double s_ = 1.0;
};

// Per-joint Kalman filter on a double integrator (constant velocity, white acceleration):
// x = [q, T qd] (scaled as above). q_acc: white-acceleration PSD [rad²/s³].
class DoubleIntegratorKf {
 public:
  void configure(double dt, double q_acc, double r);
  void reset(double q0);
  void step(double y);
  double q() const { return x_(0); }
  double qd() const { return x_(1) / dt_; }
  double innovation() const { return innovation_; }
  double innovationVar() const { return s_; }
  const Eigen::Matrix2d& covariance() const { return p_; }  // of the scaled state [rad²]

 private:
  double dt_ = 1e-3;
  double r_ = 1e-10;
  Eigen::Matrix2d qd_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d p_ = Eigen::Matrix2d::Identity();
  double innovation_ = 0.0;
  double s_ = 1.0;
};

// Direct-form-I biquad: 2nd-order Butterworth low-pass by the bilinear transform with the
// cut-off prewarped (exact -3 dB at fc).
class Butterworth2 {
 public:
  void design(double fc_hz, double fs_hz);
  void reset(double x0);  // steady state at input x0
  double step(double x);

 private:
  double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;
  double x1_ = 0, x2_ = 0, y1_ = 0, y2_ = 0;
};

// Per-estimator factories (estimator_*.cpp).
std::unique_ptr<EstimatorBase> makeNmkf(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeEkf(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeTiKf(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeKfPll(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeFdLpf(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeWindow(const DeviceModel& model, double rate_hz);
std::unique_ptr<EstimatorBase> makeLevant(const DeviceModel& model, double rate_hz, bool tanh);

// Parameter shared by the model-based filters for the gripper's triple-integrator filter.
ParameterInfo gripperJerkParameter(const DeviceNoise& noise);
// A Kalman filter's schema made self-tuning: the keys in `adaptive` (and every tau_ext_rw_j*)
// marked adaptive, and `adapt` (0/1, default 1) appended (docs/estimators.md, "Self-tuning").
std::vector<ParameterInfo> withSelfTune(std::vector<ParameterInfo> schema,
                                        std::initializer_list<std::string_view> adaptive);

}  // namespace hapticon::core::detail
