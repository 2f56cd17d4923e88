// SPDX-License-Identifier: MIT
// The named scenarios of the plant simulator: `paper`, `operator`, `static`, and `smooth`,
// `impacts`, `release`, `noisy` (motion that stresses self-tuning estimators). Their recipes,
// gains and the reasons for them are in docs/scenarios.md; the constants below are those.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "simulation/sim_random.hpp"

namespace hapticon::core {

namespace {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;

// Uniform number in [0, 1) from (seed, stream, index): stateless, so a scenario's random
// choices are a pure function of time and seed (a reset to t = 0 replays the same world).
double uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const std::uint64_t z = detail::mixSeed(detail::mixSeed(seed, stream), index);
  return double(z >> 11) * 0x1.0p-53;
}

// Critically damped second-order state-variable filter per joint, discretised with Tustin's
// rule at the control period: x'' = w^2 (y - x) - 2 w x'. Gives a smoothed position and its
// derivative (a velocity estimate) from the measurements; unity gain at DC.
class JointFilter {
 public:
  void configure(double cutoff_hz, double period_s) {
    const double w = 2.0 * kPi * cutoff_hz;
    Mat2 A;
    A << 0.0, 1.0, -w * w, -2.0 * w;
    const Vec2 b(0.0, w * w);
    const Mat2 I = Mat2::Identity();
    const Mat2 P = (I - 0.5 * period_s * A).inverse();
    M_ = P * (I + 0.5 * period_s * A);
    n_ = P * b * (0.5 * period_s);
  }
  void reset(const Vec7& y) {
    pos_ = y;
    vel_.setZero();
    prev_ = y;
  }
  void update(const Vec7& y) {
    for (int i = 0; i < kAllJoints; ++i) {
      const Vec2 x(pos_(i), vel_(i));
      const Vec2 next = M_ * x + n_ * (prev_(i) + y(i));
      pos_(i) = next(0);
      vel_(i) = next(1);
    }
    prev_ = y;
  }
  const Vec7& position() const { return pos_; }
  const Vec7& velocity() const { return vel_; }

 private:
  Mat2 M_ = Mat2::Identity();
  Vec2 n_ = Vec2::Zero();
  Vec7 pos_ = Vec7::Zero();
  Vec7 vel_ = Vec7::Zero();
  Vec7 prev_ = Vec7::Zero();
};

// Rotation vector (axis·angle [rad]) of a rotation matrix.
Vec3 rotationVector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Diagonal of B at q (joints 1-6; the motor inertia if q is not valid) and the gripper's
// inertia (joint 7) [kg·m²]: the inertia a joint-space gain is scaled by.
Vec7 jointInertia(const DeviceModel& m, const Vec7& q) {
  DynamicsWorkspace ws;
  Vec7 b = Vec7::Constant(m.inertia.gripper_inertia);
  if (computeInertia(m, q.head<6>(), ws) == KinStatus::Ok) {
    b.head<6>() = ws.terms.B.diagonal();
  } else {
    b.head<6>().setConstant(m.inertia.motor_inertia);
  }
  return b;
}

// Shared bookkeeping: set point, control period, measurement filter, gravity compensation.
class ScenarioBase : public Scenario {
 public:
  ScenarioBase(std::uint64_t seed, double cutoff_hz) : seed_(seed), cutoff_hz_(cutoff_hz) {
    filter_.configure(cutoff_hz_, period_);
  }

  void setControlPeriod(double seconds) override {
    if (!(seconds > 0.0) || !std::isfinite(seconds)) {
      throw std::invalid_argument("control period must be a positive number of seconds, got " +
                                  std::to_string(seconds));
    }
    period_ = seconds;
    filter_.configure(cutoff_hz_, period_);
    started_ = false;
  }

  PlantState initialState(const DeviceModel& m) const override {
    (void)m;
    PlantState s;
    s.q = set_point_;
    return s;
  }

 protected:
  // Runs the measurement filter; restarts it on the first call or when time goes back.
  void filterMeasurement(double t, const Vec7& q_meas) {
    if (!started_ || t < last_t_) {
      filter_.reset(q_meas);
      started_ = true;
    } else {
      filter_.update(q_meas);
    }
    last_t_ = t;
  }

  // Gravity torques at the filtered positions (at the set point if those are not valid).
  Vec6 gravityCompensation(const DeviceModel& m, const Vec6& q) const {
    Vec6 G;
    if (computeGravity(m, q, G) == KinStatus::Ok && G.allFinite()) return G;
    if (computeGravity(m, set_point_.head<6>(), G) == KinStatus::Ok) return G;
    return Vec6::Zero();
  }

  std::uint64_t seed_;
  double cutoff_hz_;
  double period_ = 1e-3;
  bool started_ = false;
  double last_t_ = 0.0;
  JointFilter filter_;
  // Middle of the reference device's shoulder range is 22.5°; 20° keeps the delta well away
  // from its singularities. Wrist at zero, gripper half open.
  Vec7 set_point_ = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, degToRad(15)).finished();
};

// ------------------------------------------------------------------------------------------
// paper: eq. (7) wrench, sigma = 0.1 rad, held by a joint-space impedance on filtered
// measurements. No friction, springs or end stops.

class PaperScenario final : public ScenarioBase {
 public:
  // Holding loop: every joint gets the same closed-loop natural frequency and damping ratio,
  // K_i = b_i w_c^2 and D_i = 2 zeta b_i w_c with b_i the diagonal of B at the set point (the
  // gripper's inertia for joint 7), on measurements low-passed at kFilterRatio·w_c.
  static constexpr double kCrossover = 50.0;  // w_c [rad/s]
  static constexpr double kZeta = 0.7;
  static constexpr double kFilterRatio = 6.0;
  static constexpr double kCutoffHz = kFilterRatio * kCrossover / (2.0 * kPi);
  static constexpr double kNoise = 0.1;  // [rad], paper section 4

  explicit PaperScenario(std::uint64_t seed) : ScenarioBase(seed, kCutoffHz) {}

  // Gains for model m [N·m/rad], [N·m·s/rad].
  void gains(const DeviceModel& m, Vec7& K, Vec7& D) const {
    const Vec7 b = jointInertia(m, set_point_);
    K = b * (kCrossover * kCrossover);
    D = b * (2.0 * kZeta * kCrossover);
  }

  std::string_view name() const override { return "paper"; }
  std::string_view description() const override {
    return "DAAAM 2018 paper section 4: external wrench of eq. (7) at the handle, Gaussian "
           "measurement noise 0.1 rad on every joint, no friction, springs or end stops; held "
           "in the workspace by a joint-space impedance (10 N*m/rad, 0.2 N*m*s/rad) with "
           "gravity compensation, on measurements low-passed at 25 Hz";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    // Eq. (7). The harmonics of t come from one sincos by complex multiplication,
    // e^{int} = (e^{it})^n (a few ulp from std::sin/cos(n t), whose own argument n t is rounded;
    // the simulator evaluates this at every RK4 stage).
    struct Z {
      double re, im;
      Z operator*(const Z& o) const { return {re * o.re - im * o.im, re * o.im + im * o.re}; }
    };
    const Z z1{std::cos(s.t), std::sin(s.t)};
    const Z z2 = z1 * z1;
    const Z z3 = z2 * z1;
    const Z z4 = z2 * z2;
    const Z z5 = z4 * z1;
    const Z z7 = z5 * z2;
    const Z z10 = z5 * z5;
    Vec6 w;
    w << 10.0 * z5.im * z3.re, 3.0 * z10.im, 4.0 * z1.re, 1.1 * z7.im, 2.4 * z4.re, 2.0;
    return w;
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    if (!gains_ready_) {
      gains(m, stiffness_, damping_);
      gains_ready_ = true;
    }
    filterMeasurement(t, q_meas);
    const Vec7& q = filter_.position();
    const Vec7& qd = filter_.velocity();
    Vec7 tau;
    tau.head<6>() = gravityCompensation(m, q.head<6>());
    tau(6) = 0.0;
    tau += stiffness_.cwiseProduct(set_point_ - q) - damping_.cwiseProduct(qd);
    return tau;
  }

  void configureEncoder(EncoderModel& enc) const override {
    enc.setNoiseStd(kNoise);
    enc.setQuantisation(false);
    enc.setAccuracyError(false);
  }

  PlantOptions plantOptions() const override {
    PlantOptions o;
    o.friction = false;
    o.springs = false;
    o.end_stops = false;
    return o;
  }

 private:
  bool gains_ready_ = false;
  Vec7 stiffness_ = Vec7::Zero();
  Vec7 damping_ = Vec7::Zero();
};

// ------------------------------------------------------------------------------------------
// The hand: shared by `operator` and the scenarios built on it (`smooth`, `impacts`, `release`,
// `noisy`).

// One sinusoid of a hand's reference motion.
struct Wave {
  double omega = 0.0, amp = 0.0, phase = 0.0;  // [rad/s], [m] or [rad], [rad]
};

// A hand's reference motion relative to the handle's home pose: per axis (3 translations [m],
// 3 rotation-vector components [rad]) a sum of kN sinusoids with seeded log-uniform frequencies
// in [min_hz, max_hz], amplitudes proportional to (0.5 + U)/omega (slow large motion, small fast
// tremor) scaled so that an axis' amplitudes add up to amp_sum[axis], seeded phases. The draws
// are uniform01(seed, stream, 3 (axis kN + c) + 0, 1, 2) for component c.
template <int kN>
class HandMotion {
 public:
  HandMotion(std::uint64_t seed, std::uint64_t stream, double min_hz, double max_hz,
             const std::array<double, 6>& amp_sum) {
    for (int axis = 0; axis < 6; ++axis) {
      double total = 0.0;
      for (int c = 0; c < kN; ++c) {
        const auto idx = static_cast<std::uint64_t>(axis * kN + c);
        Wave& w = waves_[static_cast<std::size_t>(axis)][static_cast<std::size_t>(c)];
        const double u = uniform01(seed, stream, 3 * idx);
        w.omega = 2.0 * kPi * min_hz * std::pow(max_hz / min_hz, u);
        w.amp = (0.5 + uniform01(seed, stream, 3 * idx + 1)) / w.omega;
        w.phase = 2.0 * kPi * uniform01(seed, stream, 3 * idx + 2);
        total += w.amp;
      }
      const double target = amp_sum[static_cast<std::size_t>(axis)];
      for (Wave& w : waves_[static_cast<std::size_t>(axis)])
        w.amp *= target / total;
    }
  }

  // Offset (translation [m], rotation vector [rad]) and its rate at time t [s].
  void evaluate(double t, Vec6& ref, Vec6& rate) const {
    for (int axis = 0; axis < 6; ++axis) {
      double v = 0.0, dv = 0.0;
      for (const Wave& w : waves_[static_cast<std::size_t>(axis)]) {
        v += w.amp * std::sin(w.omega * t + w.phase);
        dv += w.amp * w.omega * std::cos(w.omega * t + w.phase);
      }
      ref(axis) = v;
      rate(axis) = dv;
    }
  }

 private:
  std::array<std::array<Wave, kN>, 6> waves_{};
};

// Raised-cosine fade-in over [0, length]: the hand takes hold of the handle without a step in
// its wrench. Scales (ref, rate) in place as the product s(t)·ref, with rate by the product rule.
void fadeIn(double t, double length, Vec6& ref, Vec6& rate) {
  if (t >= length) return;
  if (t <= 0.0) {
    ref.setZero();
    rate.setZero();
    return;
  }
  const double a = kPi * t / length;
  const double s = 0.5 * (1.0 - std::cos(a));
  const double ds = 0.5 * kPi / length * std::sin(a);
  rate = s * rate + ds * ref;
  ref *= s;
}

// A hand's grasp: a Cartesian spring-damper between the hand's pose and the handle's.
struct HandImpedance {
  double stiffness;      // [N/m]
  double damping;        // [N·s/m]
  double rot_stiffness;  // [N·m/rad]
  double rot_damping;    // [N·m·s/rad]
};

Vec3 safeAxis(const Vec3& v) {
  const double n = v.norm();
  return n > 0.0 ? Vec3(v / n) : Vec3::UnitX();
}

// The handle's pose at the set point: the origin of the hands' reference motions and of the
// walls (computed once, on first use; zero if the set point is not valid for the model).
class HandHome {
 public:
  void ensure(const DeviceModel& m, const Vec7& set_point) {
    if (valid_) return;
    HandlePose pose;
    if (handleForward(m, set_point.head<6>(), pose) == KinStatus::Ok) {
      position_ = pose.position;
      rotation_ = pose.rotation;
    }
    valid_ = true;
  }
  const Vec3& position() const { return position_; }
  const Mat3& rotation() const { return rotation_; }

 private:
  bool valid_ = false;
  Vec3 position_ = Vec3::Zero();
  Mat3 rotation_ = Mat3::Identity();
};

// Wrench at the handle (f [N]; n [N·m], base frame) of a hand whose pose is home offset by
// `ref` (translation [m], rotation vector [rad]) and moving at `rate`, on the true handle state
// s (the hand is physical). f = k (x_hand - x) + b (v_hand - v); n = k_r rotvec(R_hand R^T) +
// b_r (omega_hand - omega), with omega_hand taken as the rate of the hand's rotation vector
// (first order in the rotation amplitude): this only sets the hand's damping reference.
Vec6 handWrench(const DeviceModel& m, const PlantState& s, const HandHome& home, const Vec6& ref,
                const Vec6& rate, const HandImpedance& grip) {
  HandlePose pose;
  Mat6 J;
  Vec6 jdot_qd;  // unused: pose and Jacobian from one delta state
  const Vec6 q = s.q.head<6>();
  if (handleKinematics(m, q, s.qd.head<6>(), pose, J, jdot_qd) != KinStatus::Ok) {
    return Vec6::Zero();  // the simulator reports the invalid state itself
  }
  const Vec6 twist = J * s.qd.head<6>();
  const Vec3 x_hand = home.position() + ref.head<3>();
  const Mat3 R_hand =
      Eigen::AngleAxisd(ref.tail<3>().norm(), safeAxis(ref.tail<3>())) * home.rotation();
  Vec6 w;
  w.head<3>() =
      grip.stiffness * (x_hand - pose.position) + grip.damping * (rate.head<3>() - twist.head<3>());
  w.tail<3>() = grip.rot_stiffness * rotationVector(R_hand * pose.rotation.transpose()) +
                grip.rot_damping * (rate.tail<3>() - twist.tail<3>());
  return w;
}

// A floor (x is up) the motors render from the measured pose: while the handle point is below
// floor_x [m], f_x = max(0, k depth - b v_x) [N] (k [N/m], b [N·s/m], v_x from the filtered
// joint velocities qd), never pulling the handle into the floor; adds J_h(q_meas)^T (f_x, 0..)
// to tau. Returns the penetration depth [m] (<= 0: no contact).
double renderFloor(const DeviceModel& m, const Vec7& q_meas, const Vec7& qd, double floor_x,
                   double k, double b, Vec7& tau) {
  HandlePose pose;
  Mat6 J;
  Vec6 jdot_qd;  // unused
  const Vec6 q = q_meas.head<6>();
  if (handleKinematics(m, q, Vec6::Zero(), pose, J, jdot_qd) != KinStatus::Ok) return 0.0;
  const double depth = floor_x - pose.position.x();
  if (depth > 0.0) {
    const double vx = (J * qd.head<6>())(0);
    const double fx = std::max(0.0, k * depth - b * vx);
    Vec6 w = Vec6::Zero();
    w(0) = fx;
    tau.head<6>() += J.transpose() * w;
  }
  return depth;
}

// The motors saturate at the description's torque limits.
Vec7 saturate(const DeviceModel& m, const Vec7& tau) {
  const Vec7& lim = m.motors.torque_limit;
  return tau.cwiseMax(-lim).cwiseMin(lim);
}

// The operator's hand, shared by `release` and `noisy`, which replay its motion for the same
// seed.
namespace operator_hand {
// A relaxed grasp (Kuchenbecker et al. / Hajian & Howe report 100-1000 N/m).
constexpr HandImpedance kGrip{300.0, 5.0, 1.0, 0.02};  // [N/m], [N·s/m], [N·m/rad], [N·m·s/rad]
constexpr int kComponents = 6;                         // sinusoids per axis
constexpr double kMinHz = 0.1, kMaxHz = 5.0;           // band of the hand motion
constexpr double kTranslationAmp = 0.025;              // sum of amplitudes per axis [m]
constexpr double kRotationAmp = 0.35;                  // sum of amplitudes per axis [rad]
constexpr std::array<double, 6> kAmplitudes{kTranslationAmp, kTranslationAmp, kTranslationAmp,
                                            kRotationAmp,    kRotationAmp,    kRotationAmp};
// Gripper: the hand squeezes once per period, the controller opens it with a spring.
constexpr double kSqueezePeriod = 2.0;                               // [s]
constexpr double kSqueezeMin = 0.3, kSqueezeMax = 0.8;               // duration [s]
constexpr double kSqueezeTorqueMin = 0.05, kSqueezeTorqueMax = 0.2;  // [N·m]
constexpr double kGripperStiffness = 0.3;  // [N·m/rad] toward the set point
constexpr double kGripperDamping = 0.002;  // [N·m·s/rad]
constexpr std::uint64_t kStreamSqueeze = 101;

using Motion = HandMotion<kComponents>;
Motion motion(std::uint64_t seed) {
  return Motion(seed, detail::kStreamScenario, kMinHz, kMaxHz, kAmplitudes);
}

// The hand's squeeze of the gripper [N·m] at time t [s]: event k starts in [k P, k P + P/2)
// and lasts at most 0.8 s < P/2, so one event at a time.
double squeeze(std::uint64_t seed, double t) {
  if (t < 0.0) return 0.0;
  const auto k = static_cast<std::uint64_t>(t / kSqueezePeriod);
  const double start =
      k * kSqueezePeriod + 0.5 * kSqueezePeriod * uniform01(seed, kStreamSqueeze, 3 * k);
  const double length =
      kSqueezeMin + (kSqueezeMax - kSqueezeMin) * uniform01(seed, kStreamSqueeze, 3 * k + 1);
  const double peak = kSqueezeTorqueMin + (kSqueezeTorqueMax - kSqueezeTorqueMin) *
                                              uniform01(seed, kStreamSqueeze, 3 * k + 2);
  if (t < start || t > start + length) return 0.0;
  // Raised cosine: smooth onset and release; closing is toward the lower limit.
  const double phase = (t - start) / length;
  return -peak * 0.5 * (1.0 - std::cos(2.0 * kPi * phase));
}

// The controller's gripper spring toward the set point, on the reading and a filtered velocity.
double gripperHold(double set_point, double q_meas, double qd_filtered) {
  return kGripperStiffness * (set_point - q_meas) - kGripperDamping * qd_filtered;
}
}  // namespace operator_hand

// ------------------------------------------------------------------------------------------
// operator: a hand moves the handle (0.1-5 Hz sum of sinusoids through a hand impedance) onto
// and off a virtual floor the motors render; the gripper is squeezed now and then.

class OperatorScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 100.0;
  // Virtual floor: a plane x = x_home - kFloorDepth (x is up), rendered from measurements.
  static constexpr double kFloorDepth = 0.01;       // [m] below the home handle point
  static constexpr double kFloorPush = 0.012;       // hand presses this far below home [m]
  static constexpr double kWallStiffness = 2000.0;  // [N/m]
  static constexpr double kWallDamping = 3.0;       // [N·s/m] (only while in contact)

  explicit OperatorScenario(std::uint64_t seed)
      : ScenarioBase(seed, kCutoffHz), motion_(operator_hand::motion(seed)) {}

  std::string_view name() const override { return "operator"; }
  std::string_view description() const override {
    return "A hand (300 N/m, 5 N*s/m; 1 N*m/rad, 0.02 N*m*s/rad) moves the handle with "
           "0.1-5 Hz motion, pressing onto a virtual floor (2000 N/m) the motors render with "
           "gravity compensation from the encoder readings; the gripper is squeezed every 2 s; "
           "the description's encoders (reference: 19 bit, +-150 arcsec), no Gaussian noise";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    home_.ensure(m, set_point_);
    Vec6 ref, ref_rate;
    motion_.evaluate(s.t, ref, ref_rate);
    // The translation along x (up) is biased down so that the hand presses through the floor
    // during part of each slow swing.
    ref(0) -= kFloorPush;
    return handWrench(m, s, home_, ref, ref_rate, operator_hand::kGrip);
  }

  double gripperExternalTorque(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    return operator_hand::squeeze(seed_, s.t);
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    home_.ensure(m, set_point_);
    filterMeasurement(t, q_meas);
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q_meas.head<6>());
    // Virtual floor from the measured pose; damping from the filtered velocity, only while
    // penetrating and never pulling the handle into the floor.
    renderFloor(m, q_meas, filter_.velocity(), home_.position().x() - kFloorDepth, kWallStiffness,
                kWallDamping, tau);
    tau(6) = operator_hand::gripperHold(set_point_(6), q_meas(6), filter_.velocity()(6));
    return saturate(m, tau);
  }

  void configureEncoder(EncoderModel& enc) const override {
    enc.setNoiseStd(0.0);
    enc.setQuantisation(true);
    enc.setAccuracyError(true);
  }

 private:
  operator_hand::Motion motion_;
  HandHome home_;
};

// ------------------------------------------------------------------------------------------
// static: held still at the set point by gravity compensation and a soft joint-space spring.

class StaticScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 50.0;
  static constexpr std::array<double, 7> kStiffness{2.0, 2.0, 2.0, 1.0, 1.0, 1.0, 0.05};
  static constexpr std::array<double, 7> kDamping{0.05, 0.05, 0.05, 0.03, 0.03, 0.02, 0.001};

  explicit StaticScenario(std::uint64_t seed) : ScenarioBase(seed, kCutoffHz) {}

  std::string_view name() const override { return "static"; }
  std::string_view description() const override {
    return "Device held still at the set point (20 deg shoulders, wrist at zero, gripper at "
           "15 deg) by gravity compensation and a soft joint-space spring, no hand; the "
           "description's encoders (quantisation, accuracy error, its noise)";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    (void)s;
    return Vec6::Zero();
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    filterMeasurement(t, q_meas);
    const Vec7& q = filter_.position();
    const Vec7& qd = filter_.velocity();
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q.head<6>());
    for (int i = 0; i < kAllJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      tau(i) += kStiffness[k] * (set_point_(i) - q(i)) - kDamping[k] * qd(i);
    }
    return tau;
  }

  void configureEncoder(EncoderModel& enc) const override {
    (void)enc;  // the description's own figures
  }
};

// ------------------------------------------------------------------------------------------
// smooth: a slow, smooth hand (0.05-0.8 Hz, faded in) moves the handle over the workspace; no
// floor, no taps. The controller is operator's without the floor.

class SmoothScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 100.0;            // velocity filter of the gripper's damping
  static constexpr int kComponents = 4;                 // sinusoids per axis
  static constexpr double kMinHz = 0.05, kMaxHz = 0.8;  // band of the hand motion
  static constexpr double kTranslationAmp = 0.04;       // sum of amplitudes per axis [m]
  static constexpr double kRotationAmp = 0.5;           // sum of amplitudes per axis [rad]
  static constexpr double kFadeIn = 1.0;                // [s] the hand takes hold without a step
  // Gripper: the fingers press it and ease off at one seeded frequency, from zero at t = 0.
  static constexpr double kGripperTorque = 0.02;                     // peak [N·m]
  static constexpr double kGripperMinHz = 0.1, kGripperMaxHz = 0.5;  // [Hz], log-uniform
  static constexpr std::uint64_t kStreamHand = 201, kStreamGripper = 202;
  static constexpr std::array<double, 6> kAmplitudes{
      kTranslationAmp, kTranslationAmp, kTranslationAmp, kRotationAmp, kRotationAmp, kRotationAmp};

  explicit SmoothScenario(std::uint64_t seed)
      : ScenarioBase(seed, kCutoffHz),
        motion_(seed, kStreamHand, kMinHz, kMaxHz, kAmplitudes),
        gripper_omega_(
            2.0 * kPi * kGripperMinHz *
            std::pow(kGripperMaxHz / kGripperMinHz, uniform01(seed, kStreamGripper, 0))) {}

  std::string_view name() const override { return "smooth"; }
  std::string_view description() const override {
    return "A slow, smooth hand (operator's grasp, 0.05-0.8 Hz motion of 40 mm / 0.5 rad per "
           "axis, faded in over 1 s) moves the handle over the workspace; no floor, no taps; "
           "gravity compensation from the encoder readings; the gripper pressed at 0.1-0.5 Hz; "
           "the description's encoders, no Gaussian noise. For self-tuning estimators: "
           "low-bandwidth external torque";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    home_.ensure(m, set_point_);
    Vec6 ref, ref_rate;
    motion_.evaluate(s.t, ref, ref_rate);
    fadeIn(s.t, kFadeIn, ref, ref_rate);
    return handWrench(m, s, home_, ref, ref_rate, operator_hand::kGrip);
  }

  double gripperExternalTorque(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    if (s.t <= 0.0) return 0.0;
    return -kGripperTorque * 0.5 * (1.0 - std::cos(gripper_omega_ * s.t));
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    filterMeasurement(t, q_meas);
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q_meas.head<6>());
    tau(6) = operator_hand::gripperHold(set_point_(6), q_meas(6), filter_.velocity()(6));
    return saturate(m, tau);
  }

  void configureEncoder(EncoderModel& enc) const override {
    enc.setNoiseStd(0.0);
    enc.setQuantisation(true);
    enc.setAccuracyError(true);
  }

 private:
  HandMotion<kComponents> motion_;
  double gripper_omega_;  // [rad/s]
  HandHome home_;
};

// ------------------------------------------------------------------------------------------
// impacts: the hand taps the handle onto a stiff wall the motors render, several times a
// second at seeded times, while drifting slowly sideways.

class ImpactsScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 100.0;  // velocity filter of the wall's damping
  // A firmer grasp than operator's for tapping (still inside the published 100-1000 N/m); its
  // damping keeps the sampled wall passive: kGrip.damping > kWallStiffness T/2 + kWallDamping
  // (Colgate & Schenkel) = 4 N*s/m at 1 kHz, 2.5 N*s/m at 4 kHz.
  static constexpr HandImpedance kGrip{500.0, 8.0, 1.0, 0.02};
  // Wall: the plane x = x_home - kWallGap (x is up), a one-sided spring-damper rendered from
  // the measured pose, damping from the filtered velocity, never pulling.
  static constexpr double kWallGap = 0.01;          // [m] below the home handle point
  static constexpr double kWallStiffness = 4000.0;  // [N/m]
  static constexpr double kWallDamping = 2.0;       // [N·s/m] (only while in contact)
  // Taps: time is cut into slots of kTapSlot; slot k holds a tap when u(3k) < kTapProbability,
  // starting at k kTapSlot + kTapJitter u(3k+1) and lasting kTapMin + (kTapMax - kTapMin)
  // u(3k+2), u = uniform01(seed, kStreamTaps, .). During a tap the hand's reference dips by
  // kTapDepth·(1 - cos 2 pi phase)/2 along -x: from kWallGap above the wall to
  // kTapDepth - kWallGap into it and back. A tap ends at most 0.23 s into its slot, 0.07 s
  // before the next can start.
  static constexpr double kTapSlot = 0.3;                  // [s]
  static constexpr double kTapProbability = 0.8;           // of a tap in a slot
  static constexpr double kTapJitter = 0.08;               // [s] latest start in the slot
  static constexpr double kTapMin = 0.10, kTapMax = 0.15;  // duration [s]
  static constexpr double kTapDepth = 0.02;                // [m] dip of the hand's reference
  // Slow sideways drift (y, z) so that the taps land at different points of the wall.
  static constexpr int kLateralComponents = 2;  // sinusoids per axis
  static constexpr double kLateralMinHz = 0.1, kLateralMaxHz = 0.4;
  static constexpr double kLateralAmp = 0.015;  // sum of amplitudes [m]
  static constexpr double kFadeIn = 0.5;        // [s] of the drift
  static constexpr std::array<double, 6> kLateralAmplitudes{0.0, kLateralAmp, kLateralAmp,
                                                            0.0, 0.0,         0.0};
  static constexpr std::uint64_t kStreamTaps = 301, kStreamLateral = 302;

  explicit ImpactsScenario(std::uint64_t seed)
      : ScenarioBase(seed, kCutoffHz),
        drift_(seed, kStreamLateral, kLateralMinHz, kLateralMaxHz, kLateralAmplitudes) {}

  std::string_view name() const override { return "impacts"; }
  std::string_view description() const override {
    return "A hand (500 N/m, 8 N*s/m) taps the handle onto a stiff wall (4000 N/m, 2 N*s/m, "
           "10 mm below home) the motors render from the encoder readings with gravity "
           "compensation: up to one tap per 0.3 s slot (probability 0.8, 0.10-0.15 s, seeded), "
           "slow sideways drift; the description's encoders, no Gaussian noise. For "
           "self-tuning estimators: sharp acceleration spikes at every contact";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    home_.ensure(m, set_point_);
    Vec6 ref, ref_rate;
    drift_.evaluate(s.t, ref, ref_rate);
    fadeIn(s.t, kFadeIn, ref, ref_rate);
    double start = 0.0, length = 0.0;
    if (s.t >= 0.0 && tap(static_cast<std::uint64_t>(s.t / kTapSlot), start, length) &&
        s.t >= start && s.t <= start + length) {
      const double a = 2.0 * kPi * (s.t - start) / length;
      ref(0) -= kTapDepth * 0.5 * (1.0 - std::cos(a));
      ref_rate(0) -= kTapDepth * kPi / length * std::sin(a);
    }
    return handWrench(m, s, home_, ref, ref_rate, kGrip);
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    home_.ensure(m, set_point_);
    filterMeasurement(t, q_meas);
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q_meas.head<6>());
    renderFloor(m, q_meas, filter_.velocity(), home_.position().x() - kWallGap, kWallStiffness,
                kWallDamping, tau);
    tau(6) = operator_hand::gripperHold(set_point_(6), q_meas(6), filter_.velocity()(6));
    return saturate(m, tau);
  }

  void configureEncoder(EncoderModel& enc) const override {
    enc.setNoiseStd(0.0);
    enc.setQuantisation(true);
    enc.setAccuracyError(true);
  }

 private:
  // Whether slot k holds a tap, and its start [s] and duration [s].
  bool tap(std::uint64_t k, double& start, double& length) const {
    if (!(uniform01(seed_, kStreamTaps, 3 * k) < kTapProbability)) return false;
    start =
        static_cast<double>(k) * kTapSlot + kTapJitter * uniform01(seed_, kStreamTaps, 3 * k + 1);
    length = kTapMin + (kTapMax - kTapMin) * uniform01(seed_, kStreamTaps, 3 * k + 2);
    return true;
  }

  HandMotion<kLateralComponents> drift_;
  HandHome home_;
};

// ------------------------------------------------------------------------------------------
// release: operator's hand (without the floor) until kReleaseTime, then the hand lets go and
// the handle is free on gravity compensation and a soft, lightly damped joint spring.

class ReleaseScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 50.0;    // filter of the spring's position and velocity
  static constexpr double kReleaseTime = 5.0;  // [s] the hand lets go (mid-way through 10 s)
  // The free handle's spring to the set point: K_i = b_i w^2, D_i = 2 zeta b_i w, b_i the
  // diagonal of B at the set point, w = 2 pi kFreeHz: it rings at about 2 Hz and decays with a
  // time constant 1/(zeta w) = 0.8 s. While the hand holds the handle, its grasp (about
  // 300 N/m · (0.1 m)^2 = 3 N*m/rad per joint) outweighs the spring (0.34 N*m/rad on 1-3).
  static constexpr double kFreeHz = 2.0;
  static constexpr double kFreeZeta = 0.1;

  explicit ReleaseScenario(std::uint64_t seed)
      : ScenarioBase(seed, kCutoffHz), motion_(operator_hand::motion(seed)) {}

  std::string_view name() const override { return "release"; }
  std::string_view description() const override {
    return "Operator's hand (300 N/m, 0.1-5 Hz, squeezes; no floor) moves the handle until "
           "t = 5 s, then lets go: the handle is free on gravity compensation and a soft joint "
           "spring (2 Hz, damping ratio 0.1) to the set point, the external torque zero; the "
           "description's encoders, no Gaussian noise. For self-tuning estimators: a change of "
           "regime";
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    if (s.t >= kReleaseTime) return Vec6::Zero();
    home_.ensure(m, set_point_);
    Vec6 ref, ref_rate;
    motion_.evaluate(s.t, ref, ref_rate);
    return handWrench(m, s, home_, ref, ref_rate, operator_hand::kGrip);
  }

  double gripperExternalTorque(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    if (s.t >= kReleaseTime) return 0.0;
    return operator_hand::squeeze(seed_, s.t);
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    if (!gains_ready_) {
      const Vec7 b = jointInertia(m, set_point_);
      const double w = 2.0 * kPi * kFreeHz;
      stiffness_ = b * (w * w);
      damping_ = b * (2.0 * kFreeZeta * w);
      gains_ready_ = true;
    }
    filterMeasurement(t, q_meas);
    const Vec7& q = filter_.position();
    const Vec7& qd = filter_.velocity();
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q_meas.head<6>()) +
                    stiffness_.head<6>().cwiseProduct(set_point_.head<6>() - q.head<6>()) -
                    damping_.head<6>().cwiseProduct(qd.head<6>());
    tau(6) = operator_hand::gripperHold(set_point_(6), q_meas(6), qd(6));
    return saturate(m, tau);
  }

  void configureEncoder(EncoderModel& enc) const override {
    enc.setNoiseStd(0.0);
    enc.setQuantisation(true);
    enc.setAccuracyError(true);
  }

 private:
  operator_hand::Motion motion_;
  HandHome home_;
  bool gains_ready_ = false;
  Vec7 stiffness_ = Vec7::Zero();
  Vec7 damping_ = Vec7::Zero();
};

// ------------------------------------------------------------------------------------------
// noisy: operator's hand (without the floor) under the paper's Gaussian noise on joints 1-6.

class NoisyScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 100.0;  // the gripper's velocity filter (no noise there)
  // Gravity compensation on readings low-passed at this corner: 0.1 rad of noise leaves about
  // 0.1·sqrt(T w/4) = 9 mrad at 1 kHz (0.001 N*m of G), against a lag of 2/w = 64 ms.
  static constexpr double kGravityCutoffHz = 5.0;
  static constexpr double kNoise = 0.1;  // [rad] on joints 1-6, paper section 4

  explicit NoisyScenario(std::uint64_t seed)
      : ScenarioBase(seed, kCutoffHz), motion_(operator_hand::motion(seed)) {
    slow_.configure(kGravityCutoffHz, period_);
  }

  std::string_view name() const override { return "noisy"; }
  std::string_view description() const override {
    return "Operator's hand (300 N/m, 0.1-5 Hz, squeezes; no floor) moves the handle, held by "
           "gravity compensation on readings low-passed at 5 Hz; the description's encoders "
           "plus the paper's Gaussian noise 0.1 rad on joints 1-6 (gripper without noise). For "
           "self-tuning estimators: the paper's noise on realistic motion";
  }

  void setControlPeriod(double seconds) override {
    ScenarioBase::setControlPeriod(seconds);
    slow_.configure(kGravityCutoffHz, period_);
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    home_.ensure(m, set_point_);
    Vec6 ref, ref_rate;
    motion_.evaluate(s.t, ref, ref_rate);
    return handWrench(m, s, home_, ref, ref_rate, operator_hand::kGrip);
  }

  double gripperExternalTorque(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    return operator_hand::squeeze(seed_, s.t);
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    const bool restart = !started_ || t < last_t_;
    filterMeasurement(t, q_meas);
    if (restart) {
      slow_.reset(q_meas);
    } else {
      slow_.update(q_meas);
    }
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, slow_.position().head<6>());
    tau(6) = operator_hand::gripperHold(set_point_(6), q_meas(6), filter_.velocity()(6));
    return saturate(m, tau);
  }

  void configureEncoder(EncoderModel& enc) const override {
    Vec7 sigma = Vec7::Constant(kNoise);
    sigma(6) = 0.0;
    enc.setNoiseStd(sigma);
    enc.setQuantisation(true);
    enc.setAccuracyError(true);
  }

 private:
  operator_hand::Motion motion_;
  HandHome home_;
  JointFilter slow_;
};

}  // namespace

std::vector<std::string> scenarioNames() {
  return {"paper", "operator", "static", "smooth", "impacts", "release", "noisy"};
}

std::unique_ptr<Scenario> makeScenario(std::string_view name, std::uint64_t seed) {
  if (name == "paper") return std::make_unique<PaperScenario>(seed);
  if (name == "operator") return std::make_unique<OperatorScenario>(seed);
  if (name == "static") return std::make_unique<StaticScenario>(seed);
  if (name == "smooth") return std::make_unique<SmoothScenario>(seed);
  if (name == "impacts") return std::make_unique<ImpactsScenario>(seed);
  if (name == "release") return std::make_unique<ReleaseScenario>(seed);
  if (name == "noisy") return std::make_unique<NoisyScenario>(seed);
  std::string known;
  for (const std::string& n : scenarioNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown scenario '" + std::string(name) +
                              "' (expected one of: " + known + ")");
}

}  // namespace hapticon::core
