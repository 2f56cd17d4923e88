// SPDX-License-Identifier: MIT
// The stress scenarios of the plant simulator: `smooth`, `impacts`, `release`, `noisy`, motion
// unlike the others, to stress self-tuning estimators (docs/scenarios.md).

#include <limits>
#include <memory>
#include <string_view>

#include "simulation/scenario_detail.hpp"

namespace hapticon::core::scenario_detail {
namespace {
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
    return handHeldTorque(m, q_meas, filter_.velocity(), gravityCompensation(m, q_meas.head<6>()),
                          set_point_(6), -std::numeric_limits<double>::infinity(), 0.0, 0.0);
  }

  void configureEncoder(EncoderModel& enc) const override { describedEncoder(enc); }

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
    return handHeldTorque(m, q_meas, filter_.velocity(), gravityCompensation(m, q_meas.head<6>()),
                          set_point_(6), home_.position().x() - kWallGap, kWallStiffness,
                          kWallDamping);
  }

  void configureEncoder(EncoderModel& enc) const override { describedEncoder(enc); }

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

  void configureEncoder(EncoderModel& enc) const override { describedEncoder(enc); }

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

std::unique_ptr<Scenario> makeStressScenario(std::string_view name, std::uint64_t seed) {
  if (name == "smooth") return std::make_unique<SmoothScenario>(seed);
  if (name == "impacts") return std::make_unique<ImpactsScenario>(seed);
  if (name == "release") return std::make_unique<ReleaseScenario>(seed);
  if (name == "noisy") return std::make_unique<NoisyScenario>(seed);
  return nullptr;
}

}  // namespace hapticon::core::scenario_detail
