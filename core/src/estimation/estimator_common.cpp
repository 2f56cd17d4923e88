// SPDX-License-Identifier: MIT
// The estimator factory, the shared parameter bookkeeping and the per-joint filters.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "estimation/estimator_detail.hpp"
#include "estimation/self_tune_detail.hpp"
#include "hapticon/core/estimation/offline_tune.hpp"

namespace hapticon::core {
namespace detail {

EstimatorBase::EstimatorBase(std::string name, double rate_hz, std::vector<ParameterInfo> schema)
    : name_(std::move(name)), rate_hz_(rate_hz), dt_(1.0 / rate_hz), schema_(std::move(schema)) {
  values_.reserve(schema_.size());
  for (const ParameterInfo& p : schema_)
    values_.push_back(p.default_value);
  pinned_.assign(schema_.size(), 0);
  adapt_index_ = schema_.size();
  for (std::size_t i = 0; i < schema_.size(); ++i) {
    if (schema_[i].key == "adapt") adapt_index_ = i;
  }
}

EstimatorBase::~EstimatorBase() = default;

void EstimatorBase::enableSelfTune(const DeviceModel& model) {
  if (adapt_index_ < schema_.size()) {
    tuner_ = std::make_unique<SelfTuner>(name_, model, rate_hz_, schema_);
  }
}

bool EstimatorBase::pinnedAt(std::size_t index) const noexcept {
  return index < pinned_.size() && pinned_[index] != 0;
}

void EstimatorBase::releaseParameterAt(std::size_t index) noexcept {
  if (index < pinned_.size()) pinned_[index] = 0;
}

SelfTuneStatus EstimatorBase::selfTuneStatus() const {
  SelfTuneStatus s;
  s.supported = tuner_ != nullptr;
  if (!tuner_) return s;
  s.enabled = values_[adapt_index_] > 0.5;
  s.held = held_;
  s.async = tuner_->async();
  s.tunes = tuner_->tunes();
  s.late = tuner_->late();
  s.skipped = tuner_->skipped();
  s.last_tune_t = tuner_->lastTuneT();
  s.search_cpu_s = tuner_->searchCpuS();
  return s;
}

void EstimatorBase::setAsyncTuning(bool async) {
  if (tuner_) tuner_->setAsync(async);
}

bool EstimatorBase::runPendingTune() {
  return tuner_ && tuner_->run();
}

bool EstimatorBase::tuneOn(std::span<const EstimatorInput> samples) {
  if (!tuner_ || values_[adapt_index_] < 0.5) return false;
  if (double(samples.size()) < kMinTuneSeconds * rate_hz_) return false;
  if (!tuner_->searchNow(samples, values_, pinned_)) return false;
  applyParameters();
  return true;
}

double EstimatorBase::parameterAt(std::size_t index) const noexcept {
  return index < values_.size() ? values_[index] : std::numeric_limits<double>::quiet_NaN();
}

bool EstimatorBase::setParameterAt(std::size_t index, double value) noexcept {
  if (parameterRefusal(index, value) != nullptr) return false;
  const ParameterInfo& p = schema_[index];
  values_[index] = value;
  if (p.adaptive) pinned_[index] = 1;  // an explicit value wins over the adaptation
  applyParameters();
  if (p.resets_state && started_) resetState(q_last_);
  return true;
}

void EstimatorBase::reset(const Vec7& q0) {
  q_last_ = q0;
  started_ = true;
  nis_run_ = 0;
  since_full_check_ = 0;
  pending_restart_ = RestartReason::None;
  resetState(q0);
  if (tuner_) tuner_->restartWindow();
}

void EstimatorBase::step(const EstimatorInput& in, EstimatorOutput& out) {
  out.restarted = false;
  if (!in.q_meas.allFinite() || !in.tau_m.allFinite()) {
    out.valid = false;  // a corrupt sample is skipped; the state is kept
  } else {
    if (!started_) reset(in.q_meas);
    q_last_ = in.q_meas;
    const bool adapting = tuner_ && values_[adapt_index_] > 0.5 && !held_;
    if (tuner_ && tuner_->due(in.t, values_, pinned_, !adapting)) applyParameters();
    doStep(in, out);
    RestartReason why = pending_restart_;
    pending_restart_ = RestartReason::None;
    if (why == RestartReason::None) why = checkGuard(in, out);
    if (why != RestartReason::None) restartFromMeasurement(in, why, out);
    if (adapting) tuner_->record(in, values_, pinned_);
  }
  out.restarts = restarts_;
  out.last_restart = last_restart_;
}

DeviceNoise deviceNoise(const DeviceModel& model) {
  DeviceNoise n;
  const int bits = std::clamp(model.encoders.bits_per_turn, 1, 40);
  n.lsb = 2.0 * kPi / std::ldexp(1.0, bits);
  n.sigma_quant = n.lsb / std::sqrt(12.0);
  n.accuracy = degToRad(model.encoders.accuracy_arcsec / 3600.0);
  // The accuracy error is bounded and a smooth function of the angle; to a filter it is an
  // error it cannot tell from motion. Counting it with the std of a uniform error on [-a, a],
  // a/sqrt(3), makes the filter trust the encoder only as far as its accuracy: on the
  // `operator` scenario this is also the best hand-found value (docs/estimation-results.md).
  // Quantisation (LSB/sqrt(12)) and additive noise add in quadrature.
  const double accuracy_std = n.accuracy / std::sqrt(3.0);
  n.sigma_q = std::sqrt(n.sigma_quant * n.sigma_quant + accuracy_std * accuracy_std +
                        model.encoders.noise_std * model.encoders.noise_std);
  double tau = 0.0;
  for (int i = 0; i < kModelJoints; ++i)
    tau += model.motors.torque_limit(i);
  n.tau_scale = tau / kModelJoints;
  n.b_min = model.inertia.motor_inertia;
  return n;
}

ParameterInfo gripperJerkParameter(const DeviceNoise& noise) {
  (void)noise;
  return {"gripper_jerk",
          "rad/s^2.5",
          "gripper (joint 7) filter: square root of the white-jerk PSD of its triple integrator",
          3.0e3,
          1.0,
          1.0e7,
          true,
          false};
}

std::vector<ParameterInfo> withSelfTune(std::vector<ParameterInfo> schema,
                                        std::initializer_list<std::string_view> adaptive) {
  for (ParameterInfo& p : schema) {
    for (std::string_view k : adaptive)
      p.adaptive = p.adaptive || p.key == k;
    p.adaptive = p.adaptive || p.key.rfind("tau_ext_rw_j", 0) == 0;
  }
  ParameterInfo adapt{"adapt",
                      "0/1/2",
                      "1: self-tuning on: the adaptive noise intensities are searched on every "
                      "window of measurements by the multi-step prediction error and follow the "
                      "motion (an explicit value pins a key); 2: the same search by the "
                      "innovation likelihood (for comparison); 0: they stay as they are",
                      1.0,
                      0.0,
                      2.0,
                      false,
                      false};
  schema.push_back(adapt);
  return schema;
}

// ---------------------------------------------------------------- TripleIntegratorKf

void TripleIntegratorKf::configure(double dt, double q_jerk, double r, double q_bias,
                                   double p0_bias) {
  dt_ = dt;
  r_ = r;
  q_jerk_ = q_jerk;
  p0_bias_ = p0_bias;
  phi_ << 1, 1, 0.5, 0,  //
      0, 1, 1, 0,        //
      0, 0, 1, 0,        //
      0, 0, 0, 1;
  const double t5 = q_jerk * std::pow(dt, 5);
  qd_.setZero();
  qd_.topLeftCorner<3, 3>() << 1.0 / 20, 1.0 / 8, 1.0 / 6,  //
      1.0 / 8, 1.0 / 3, 1.0 / 2,                            //
      1.0 / 6, 1.0 / 2, 1.0;
  qd_.topLeftCorner<3, 3>() *= t5;
  qd_(3, 3) = q_bias * dt;
}

void TripleIntegratorKf::reset(double q0) {
  x_ << q0, 0, 0, 0;
  // Initial uncertainty: the measurement's, 1 rad/s and 100 rad/s² (scaled), the bias prior.
  p_.setZero();
  p_(0, 0) = r_;
  p_(1, 1) = dt_ * dt_;
  p_(2, 2) = std::pow(100.0 * dt_ * dt_, 2);
  p_(3, 3) = p0_bias_;
  innovation_ = 0.0;
  s_ = r_;
}

void TripleIntegratorKf::step(double y) {
  x_ = phi_ * x_;
  p_ = phi_ * p_ * phi_.transpose() + qd_;
  // H = [1 0 0 1]
  const Vec4 ph = p_.col(0) + p_.col(3);
  s_ = ph(0) + ph(3) + r_;
  innovation_ = y - x_(0) - x_(3);
  const Vec4 k = ph / s_;
  x_ += k * innovation_;
  // Joseph form: (I - k h) P (I - k h)^T + r k k^T
  Mat4 a = Mat4::Identity();
  a.col(0) -= k;
  a.col(3) -= k;
  p_ = a * p_ * a.transpose() + r_ * k * k.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
}

// ---------------------------------------------------------------- DoubleIntegratorKf

void DoubleIntegratorKf::configure(double dt, double q_acc, double r) {
  dt_ = dt;
  r_ = r;
  const double t3 = q_acc * dt * dt * dt;
  qd_ << t3 / 3, t3 / 2, t3 / 2, t3;
}

void DoubleIntegratorKf::reset(double q0) {
  x_ << q0, 0;
  p_.setZero();
  p_(0, 0) = r_;
  p_(1, 1) = dt_ * dt_;
  innovation_ = 0.0;
  s_ = r_;
}

void DoubleIntegratorKf::step(double y) {
  Eigen::Matrix2d phi;
  phi << 1, 1, 0, 1;
  x_ = phi * x_;
  p_ = phi * p_ * phi.transpose() + qd_;
  s_ = p_(0, 0) + r_;
  innovation_ = y - x_(0);
  const Eigen::Vector2d k = p_.col(0) / s_;
  x_ += k * innovation_;
  Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  a.col(0) -= k;
  p_ = a * p_ * a.transpose() + r_ * k * k.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
}

// ---------------------------------------------------------------- Butterworth2

void Butterworth2::design(double fc_hz, double fs_hz) {
  const double k = std::tan(kPi * fc_hz / fs_hz);
  const double k2 = k * k;
  const double sqrt2 = std::sqrt(2.0);
  const double norm = 1.0 / (1.0 + sqrt2 * k + k2);
  b0_ = k2 * norm;
  b1_ = 2.0 * b0_;
  b2_ = b0_;
  a1_ = 2.0 * (k2 - 1.0) * norm;
  a2_ = (1.0 - sqrt2 * k + k2) * norm;
}

void Butterworth2::reset(double x0) {
  x1_ = x2_ = y1_ = y2_ = x0;
}

double Butterworth2::step(double x) {
  const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
  x2_ = x1_;
  x1_ = x;
  y2_ = y1_;
  y1_ = y;
  return y;
}

}  // namespace detail

bool tuneOn(Estimator& e, std::span<const EstimatorInput> samples) {
  auto* base = dynamic_cast<detail::EstimatorBase*>(&e);
  return base != nullptr && base->tuneOn(samples);
}

std::unique_ptr<Estimator> makeFixedEstimator(std::string_view name, const DeviceModel& model,
                                              double rate_hz) {
  std::unique_ptr<Estimator> e = makeEstimator(name, model, rate_hz);
  if (hasParameter(*e, "adapt")) e->setParameter("adapt", 0.0);
  return e;
}

bool hasParameter(const Estimator& e, std::string_view key) {
  for (const ParameterInfo& p : e.parameters()) {
    if (p.key == key) return true;
  }
  return false;
}

void Estimator::releaseAll() noexcept {
  const std::vector<ParameterInfo>& schema = parameters();
  for (std::size_t i = 0; i < schema.size(); ++i) {
    if (schema[i].adaptive) releaseParameterAt(i);
  }
}

int Estimator::parameterIndex(std::string_view key) const noexcept {
  const std::vector<ParameterInfo>& schema = parameters();
  for (std::size_t i = 0; i < schema.size(); ++i) {
    if (schema[i].key == key) return static_cast<int>(i);
  }
  return -1;
}

const char* Estimator::parameterRefusal(std::size_t index, double value) const noexcept {
  const std::vector<ParameterInfo>& schema = parameters();
  if (index >= schema.size()) return "no such parameter";
  if (!std::isfinite(value)) return "not a finite value";
  if (value < schema[index].min_value || value > schema[index].max_value) return "out of range";
  return nullptr;
}

namespace {

// The index of `key` in e's schema; throws std::invalid_argument listing the known keys.
std::size_t knownIndex(const Estimator& e, std::string_view key) {
  const int i = e.parameterIndex(key);
  if (i >= 0) return static_cast<std::size_t>(i);
  std::string known;
  for (const ParameterInfo& p : e.parameters())
    known += (known.empty() ? "" : ", ") + p.key;
  throw std::invalid_argument(std::string(e.name()) + ": unknown parameter '" + std::string(key) +
                              "' (known: " + known + ")");
}

}  // namespace

double Estimator::parameter(std::string_view key) const {
  return parameterAt(knownIndex(*this, key));
}

bool Estimator::pinned(std::string_view key) const {
  return pinnedAt(knownIndex(*this, key));
}

void Estimator::releaseParameter(std::string_view key) {
  releaseParameterAt(knownIndex(*this, key));
}

void Estimator::setParameter(std::string_view key, double value) {
  const std::size_t i = knownIndex(*this, key);
  if (parameterRefusal(i, value) != nullptr) {
    const ParameterInfo& p = parameters()[i];
    std::ostringstream os;
    os << name() << ": parameter '" << p.key << "' = " << value << " is out of range ["
       << p.min_value << ", " << p.max_value << "] " << p.unit << " (expected a finite value)";
    throw std::invalid_argument(os.str());
  }
  setParameterAt(i, value);
}

std::vector<std::string> estimatorNames() {
  return {"nmkf", "ti-kf", "kf-pll", "fd-lpf", "window", "levant", "levant-tanh", "ekf"};
}

std::unique_ptr<Estimator> makeEstimator(std::string_view name, const DeviceModel& model,
                                         double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz < 10.0 || rate_hz > 1.0e6) {
    std::ostringstream os;
    os << "estimator '" << name << "': sample rate " << rate_hz
       << " Hz is out of range (expected 10 to 1e6 Hz)";
    throw std::invalid_argument(os.str());
  }
  std::unique_ptr<detail::EstimatorBase> e;
  if (name == "nmkf") e = detail::makeNmkf(model, rate_hz);
  if (name == "ti-kf") e = detail::makeTiKf(model, rate_hz);
  if (name == "kf-pll") e = detail::makeKfPll(model, rate_hz);
  if (name == "fd-lpf") e = detail::makeFdLpf(model, rate_hz);
  if (name == "window") e = detail::makeWindow(model, rate_hz);
  if (name == "levant") e = detail::makeLevant(model, rate_hz, false);
  if (name == "levant-tanh") e = detail::makeLevant(model, rate_hz, true);
  if (name == "ekf") e = detail::makeEkf(model, rate_hz);
  if (!e) {
    std::string known;
    for (const std::string& n : estimatorNames())
      known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown estimator '" + std::string(name) + "' (known: " + known +
                                ")");
  }
  e->setGuardLimits(detail::guardLimits(model));
  e->initialise();
  e->enableSelfTune(model);
  return e;
}

}  // namespace hapticon::core
