// SPDX-License-Identifier: MIT
#pragma once
// What the plant simulator's scenarios share (scenarios.cpp: paper, operator, static;
// scenarios_stress.cpp: smooth, impacts, release, noisy): stateless seeded draws, the
// measurement filter, the base class with its set point and gravity compensation, the
// operator's hand (its motion, impedance, home pose and gripper), the rendered floor and the
// hand-held controller. Recipes and constants: docs/scenarios.md.
//
// Threads: as Scenario (each instance is used by one thread); everything here is real-time safe.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "simulation/sim_random.hpp"

namespace hapticon::core::scenario_detail {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;

// Uniform number in [0, 1) from (seed, stream, index): stateless, so a scenario's random
// choices are a pure function of time and seed (a reset to t = 0 replays the same world).
inline double uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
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
inline Vec3 rotationVector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Diagonal of B at q (joints 1-6; the motor inertia if q is not valid) and the gripper's
// inertia (joint 7) [kg·m²]: the inertia a joint-space gain is scaled by.
inline Vec7 jointInertia(const DeviceModel& m, const Vec7& q) {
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

  // The holding controller of `static` (and `push`): gravity compensation at the filtered
  // positions plus a soft joint-space spring and damper to the set point.
  static constexpr std::array<double, 7> kHoldStiffness{2.0, 2.0, 2.0, 1.0, 1.0, 1.0, 0.05};
  static constexpr std::array<double, 7> kHoldDamping{0.05, 0.05, 0.05, 0.03, 0.03, 0.02, 0.001};
  Vec7 holdingTorque(const DeviceModel& m, double t, const Vec7& q_meas) {
    filterMeasurement(t, q_meas);
    const Vec7& q = filter_.position();
    const Vec7& qd = filter_.velocity();
    Vec7 tau = Vec7::Zero();
    tau.head<6>() = gravityCompensation(m, q.head<6>());
    for (int i = 0; i < kAllJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      tau(i) += kHoldStiffness[k] * (set_point_(i) - q(i)) - kHoldDamping[k] * qd(i);
    }
    return tau;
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
inline void fadeIn(double t, double length, Vec6& ref, Vec6& rate) {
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

inline Vec3 safeAxis(const Vec3& v) {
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
inline Vec6 handWrench(const DeviceModel& m, const PlantState& s, const HandHome& home, const Vec6& ref,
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
inline double renderFloor(const DeviceModel& m, const Vec7& q_meas, const Vec7& qd, double floor_x,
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
inline Vec7 saturate(const DeviceModel& m, const Vec7& tau) {
  const Vec7& lim = m.motors.torque_limit;
  return tau.cwiseMax(-lim).cwiseMin(lim);
}

// The operator's hand, shared by `release` and `noisy`, which replay its motion for the same
// seed.
namespace operator_hand {
// A relaxed grasp (Kuchenbecker et al. / Hajian & Howe report 100-1000 N/m).
inline constexpr HandImpedance kGrip{300.0, 5.0, 1.0, 0.02};  // [N/m], [N·s/m], [N·m/rad], [N·m·s/rad]
inline constexpr int kComponents = 6;                         // sinusoids per axis
inline constexpr double kMinHz = 0.1, kMaxHz = 5.0;           // band of the hand motion
inline constexpr double kTranslationAmp = 0.025;              // sum of amplitudes per axis [m]
inline constexpr double kRotationAmp = 0.35;                  // sum of amplitudes per axis [rad]
inline constexpr std::array<double, 6> kAmplitudes{kTranslationAmp, kTranslationAmp, kTranslationAmp,
                                            kRotationAmp,    kRotationAmp,    kRotationAmp};
// Gripper: the hand squeezes once per period, the controller opens it with a spring.
inline constexpr double kSqueezePeriod = 2.0;                               // [s]
inline constexpr double kSqueezeMin = 0.3, kSqueezeMax = 0.8;               // duration [s]
inline constexpr double kSqueezeTorqueMin = 0.05, kSqueezeTorqueMax = 0.2;  // [N·m]
inline constexpr double kGripperStiffness = 0.3;  // [N·m/rad] toward the set point
inline constexpr double kGripperDamping = 0.002;  // [N·m·s/rad]
inline constexpr std::uint64_t kStreamSqueeze = 101;

using Motion = HandMotion<kComponents>;
inline Motion motion(std::uint64_t seed) {
  return Motion(seed, detail::kStreamScenario, kMinHz, kMaxHz, kAmplitudes);
}

// The hand's squeeze of the gripper [N·m] at time t [s]: event k starts in [k P, k P + P/2)
// and lasts at most 0.8 s < P/2, so one event at a time.
inline double squeeze(std::uint64_t seed, double t) {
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
inline double gripperHold(double set_point, double q_meas, double qd_filtered) {
  return kGripperStiffness * (set_point - q_meas) - kGripperDamping * qd_filtered;
}
}  // namespace operator_hand

// The controller of the hand-held scenarios (`operator`, `smooth`, `impacts`): gravity
// compensation (`gravity`, at the measured pose), the floor the motors render when floor_x is
// finite (renderFloor with stiffness k, damping b), the gripper held at its set point, within
// the torque limits. qd: the filtered joint velocities.
inline Vec7 handHeldTorque(const DeviceModel& m, const Vec7& q_meas, const Vec7& qd,
                           const Vec6& gravity, double gripper_set_point, double floor_x, double k,
                           double b) {
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = gravity;
  if (std::isfinite(floor_x)) renderFloor(m, q_meas, qd, floor_x, k, b, tau);
  tau(6) = operator_hand::gripperHold(gripper_set_point, q_meas(6), qd(6));
  return saturate(m, tau);
}

// The description's own encoders: quantised, with their accuracy error, no added noise.
inline void describedEncoder(EncoderModel& enc) {
  enc.setNoiseStd(0.0);
  enc.setQuantisation(true);
  enc.setAccuracyError(true);
}

// The stress scenarios (scenarios_stress.cpp): `smooth`, `impacts`, `release`, `noisy`, or
// nullptr for another name.
std::unique_ptr<Scenario> makeStressScenario(std::string_view name, std::uint64_t seed);
// `push` (scenario_push.cpp): a known hand force down and a release, for the haptic scene.
std::unique_ptr<Scenario> makePushScenario(std::uint64_t seed);

}  // namespace hapticon::core::scenario_detail
