// SPDX-License-Identifier: MIT
#pragma once
// Internals shared by the estimators (core/src/estimator_*.cpp): the parameter table every
// estimator keeps apart from its state, the per-joint triple-integrator Kalman filter (ti-kf's
// building block and the gripper filter of the model-based estimators), a 2nd-order Butterworth
// section, and the factories of the individual estimators.
//
// Threads: as Estimator (one owning thread).

#include <array>
#include <initializer_list>
#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core::detail {

class SelfTuner;

// Parameter table plus the bookkeeping of setParameter/reset that every estimator shares:
// validation lives here once; subclasses implement applyParameters() (recompute derived
// constants, never allocate) and resetState().
class EstimatorBase : public Estimator {
 public:
  EstimatorBase(std::string name, double rate_hz, std::vector<ParameterInfo> schema);
  ~EstimatorBase() override;

  std::string_view name() const final { return name_; }
  const std::vector<ParameterInfo>& parameters() const final { return schema_; }
  double parameter(std::string_view key) const final;
  void setParameter(std::string_view key, double value) final;
  void reset(const Vec7& q0) final;
  void step(const EstimatorInput& in, EstimatorOutput& out) final;

  bool pinned(std::string_view key) const final;
  void releaseParameter(std::string_view key) final;
  void holdAdaptation(bool hold) final { held_ = hold; }
  SelfTuneStatus selfTuneStatus() const final;
  void setAsyncTuning(bool async) final;
  bool runPendingTune() final;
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

 public:
  // Two-phase construction: the factory calls this once the subclass is complete.
  void initialise() { applyParameters(); }

 private:
  std::size_t indexOf(std::string_view key) const;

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

 private:
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  using Mat4 = Eigen::Matrix<double, 4, 4>;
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
