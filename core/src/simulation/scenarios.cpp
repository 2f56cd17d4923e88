// SPDX-License-Identifier: MIT
// The named scenarios of the plant simulator: `paper`, `operator`, `static`. Their recipes,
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
    DynamicsWorkspace ws;
    Vec7 b = Vec7::Constant(m.inertia.gripper_inertia);
    if (computeInertia(m, set_point_.head<6>(), ws) == KinStatus::Ok) {
      b.head<6>() = ws.terms.B.diagonal();
    } else {
      b.head<6>().setConstant(m.inertia.motor_inertia);
    }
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

}  // namespace

std::vector<std::string> scenarioNames() {
  return {"paper", "operator", "static"};
}

std::unique_ptr<Scenario> makeScenario(std::string_view name, std::uint64_t seed) {
  if (name == "paper") return std::make_unique<PaperScenario>(seed);
  if (name == "operator") return std::make_unique<OperatorScenario>(seed);
  if (name == "static") return std::make_unique<StaticScenario>(seed);
  std::string known;
  for (const std::string& n : scenarioNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown scenario '" + std::string(name) +
                              "' (expected one of: " + known + ")");
}

}  // namespace hapticon::core
