// SPDX-License-Identifier: MIT
// push: a hand presses the handle straight down with a known force and lets go, for the haptic
// scene's wall test (docs/scenarios.md, docs/haptics.md): the penetration into a rendered wall
// is then bounded by the closed form f / k.

#include <cmath>
#include <memory>
#include <string_view>

#include "simulation/scenario_detail.hpp"

namespace hapticon::core::scenario_detail {

namespace {

class PushScenario final : public ScenarioBase {
 public:
  static constexpr double kCutoffHz = 50.0;
  static constexpr double kForce = 3.0;    // [N], along -x (down, with gravity)
  static constexpr double kStart = 0.3;    // the push starts rising [s]
  static constexpr double kRise = 0.2;     // raised-cosine rise and fall [s]
  static constexpr double kRelease = 1.5;  // the fall starts [s]

  explicit PushScenario(std::uint64_t seed) : ScenarioBase(seed, kCutoffHz) {}

  std::string_view name() const override { return "push"; }
  std::string_view description() const override {
    return "A hand presses the handle point straight down (-x, along gravity) with 3 N: a "
           "raised-cosine rise from 0.3 s to 0.5 s, held, let go from 1.5 s to 1.7 s; no hand "
           "impedance. Otherwise as static (set point, holding controller, the description's "
           "encoders)";
  }

  // The push's magnitude at t [N] (0 .. kForce).
  static double force(double t) {
    const auto rise = [](double x) {
      if (x <= 0.0) return 0.0;
      if (x >= 1.0) return 1.0;
      return 0.5 - 0.5 * std::cos(kPi * x);
    };
    return kForce * (rise((t - kStart) / kRise) - rise((t - kRelease) / kRise));
  }

  Vec6 externalWrench(const DeviceModel& m, const PlantState& s) override {
    (void)m;
    Vec6 w = Vec6::Zero();
    w(0) = -force(s.t);
    return w;
  }

  Vec7 controllerTorque(const DeviceModel& m, double t, const Vec7& q_meas) override {
    return holdingTorque(m, t, q_meas);
  }

  void configureEncoder(EncoderModel& enc) const override { (void)enc; }
};

}  // namespace

std::unique_ptr<Scenario> makePushScenario(std::uint64_t seed) {
  return std::make_unique<PushScenario>(seed);
}

}  // namespace hapticon::core::scenario_detail
