// SPDX-License-Identifier: MIT
// The named scenarios of the plant simulator: `paper`, `operator`, `static` here, and the factory
// of all of them; `smooth`, `impacts`, `release`, `noisy` (motion that stresses self-tuning
// estimators) in scenarios_stress.cpp. Their recipes, gains and the reasons for them are in
// docs/scenarios.md; the constants below are those.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "simulation/scenario_detail.hpp"

namespace hapticon::core {

namespace {

using namespace scenario_detail;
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
    o.drives = false;  // the recorded torque is the one the joints feel
    return o;
  }

 private:
  bool gains_ready_ = false;
  Vec7 stiffness_ = Vec7::Zero();
  Vec7 damping_ = Vec7::Zero();
};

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
    // Virtual floor from the measured pose; damping from the filtered velocity, only while
    // penetrating and never pulling the handle into the floor.
    return handHeldTorque(m, q_meas, filter_.velocity(), gravityCompensation(m, q_meas.head<6>()),
                          set_point_(6), home_.position().x() - kFloorDepth, kWallStiffness,
                          kWallDamping);
  }

  void configureEncoder(EncoderModel& enc) const override { describedEncoder(enc); }

 private:
  operator_hand::Motion motion_;
  HandHome home_;
};

// ------------------------------------------------------------------------------------------
// static: held still at the set point by gravity compensation and a soft joint-space spring.

class StaticScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 50.0;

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
    return holdingTorque(m, t, q_meas);
  }

  void configureEncoder(EncoderModel& enc) const override {
    (void)enc;  // the description's own figures
  }
};

}  // namespace

std::vector<std::string> scenarioNames() {
  return {"paper", "operator", "static", "smooth", "impacts", "release", "noisy", "push"};
}

std::unique_ptr<Scenario> makeScenario(std::string_view name, std::uint64_t seed) {
  if (name == "paper") return std::make_unique<PaperScenario>(seed);
  if (name == "operator") return std::make_unique<OperatorScenario>(seed);
  if (name == "static") return std::make_unique<StaticScenario>(seed);
  if (name == "push") return scenario_detail::makePushScenario(seed);
  if (std::unique_ptr<Scenario> s = scenario_detail::makeStressScenario(name, seed)) return s;
  std::string known;
  for (const std::string& n : scenarioNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown scenario '" + std::string(name) +
                              "' (expected one of: " + known + ")");
}

}  // namespace hapticon::core
