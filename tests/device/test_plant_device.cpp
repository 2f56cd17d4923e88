// SPDX-License-Identifier: MIT
// The sim backend's option plant_device (an as-built unit the plant and its encoders follow):
// nothing of the unit leaks to the engine side. The engine's description, its estimator and its
// control law are the nominal's; the unit's encoder zero offsets reach the engine only as what
// the encoders read.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "hapticon/device/backends.hpp"

namespace hapticon::device {
namespace {

using core::Vec6;
using core::Vec7;

constexpr double kArcsec = core::kPi / (180.0 * 3600.0);

std::string writeUnit(const core::DeviceModel& unit, const std::string& name) {
  const std::string path = (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) /
                            ("plant_device_" + name + "_" + std::to_string(::getpid()) + ".json"))
                               .string();
  std::ofstream f(path, std::ios::binary);
  f << core::deviceModelToJson(unit);
  f.close();
  EXPECT_TRUE(f.good()) << path;
  return path;
}

TEST(PlantDevice, TheEngineKnowsOnlyTheNominalAndReadsTheUnitsOffsetsAsMeasurements) {
  const core::DeviceModel nominal = core::loadDeviceModel(core::referenceDevicePath());
  ASSERT_TRUE(nominal.encoders.zero_offset.isZero(0.0));
  const core::DeviceModel unit = core::makeAsBuiltUnit(nominal, 5);
  // The unit differs from the nominal in every way the test looks at.
  ASSERT_GT(unit.encoders.zero_offset.cwiseAbs().minCoeff(), 100.0 * kArcsec);
  ASSERT_GT(std::abs(unit.inertia.forearm_mass - nominal.inertia.forearm_mass), 1e-3);
  ASSERT_GT((unit.gravity.g - nominal.gravity.g).norm(), 1e-3);
  const std::string path = writeUnit(unit, "leak");

  registerBuiltinBackends();
  core::DeviceBackendConfig cfg;
  cfg.rate_hz = 1000.0;
  cfg.seed = 21;
  cfg.options["scenario"] = "static";
  cfg.options["plant_device"] = path;
  core::EngineOptions eo;
  eo.try_realtime = false;
  eo.lock_memory = false;
  core::Engine engine(nominal, core::makeDeviceBackend("sim", nominal, cfg),
                      core::makeEstimator("nmkf", nominal, 1000.0), eo);
  std::filesystem::remove(path);  // loaded: the file is not needed any more

  // The engine's description is the nominal, field for field.
  const core::DeviceModel& m = engine.model();
  EXPECT_TRUE(m.encoders.zero_offset.isZero(0.0));
  EXPECT_EQ(m.inertia.upper_arm_mass, nominal.inertia.upper_arm_mass);
  EXPECT_EQ(m.inertia.forearm_mass, nominal.inertia.forearm_mass);
  EXPECT_EQ(m.inertia.platform_mass, nominal.inertia.platform_mass);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_EQ(m.inertia.wrist[k].mass, nominal.inertia.wrist[k].mass) << "wrist body " << k;
  EXPECT_EQ(m.gravity.g, nominal.gravity.g);
  EXPECT_EQ(m.friction.viscous, nominal.friction.viscous);
  EXPECT_EQ(m.friction.coulomb, nominal.friction.coulomb);
  EXPECT_EQ(core::deviceModelToJson(m), core::deviceModelToJson(nominal));

  auto sub = engine.subscribe();
  engine.connect();
  const auto force = engine.enableForce(true);
  ASSERT_TRUE(force.posted());
  engine.runCycles(1);
  ASSERT_TRUE(engine.commandResult(force.seq).has_value());
  ASSERT_TRUE(engine.commandResult(force.seq)->ok);
  engine.runCycles(599);
  ASSERT_EQ(engine.status().fault_count, 0u);

  // Twins of the engine's estimator, fed what the engine fed its own: one built on the nominal
  // (must agree with the engine's), one on the unit (must not).
  auto twin_nominal = core::makeEstimator("nmkf", nominal, 1000.0);
  auto twin_unit = core::makeEstimator("nmkf", unit, 1000.0);
  core::EstimatorOutput out_nominal, out_unit;
  bool started = false;
  Vec7 tau_prev = Vec7::Zero();
  // Half an LSB of the 19-bit encoders on top of the accuracy bound.
  const double bound = nominal.encoders.accuracy_arcsec * kArcsec + core::kPi / 524288.0;
  double worst_offset_error = 0.0, worst_nominal_twin = 0.0, worst_unit_twin = 0.0;
  double worst_gravity_nominal = 0.0, worst_gravity_unit = 0.0;
  int samples = 0;
  core::TelemetrySample s;
  while (sub->pop(s)) {
    ASSERT_TRUE(s.has_truth);
    ASSERT_TRUE(s.measurement_usable) << "cycle " << s.cycle;
    ++samples;
    // The measured angles are the unit's readings minus the nominal's (zero) offsets.
    const Vec7 seen = s.q_meas - s.true_q;
    worst_offset_error =
        std::max(worst_offset_error, (seen - unit.encoders.zero_offset).cwiseAbs().maxCoeff());

    core::EstimatorInput in;
    in.t = s.t;
    in.q_meas = s.q_meas;
    in.tau_m = tau_prev;
    if (!started) {
      twin_nominal->reset(s.q_meas);
      twin_unit->reset(s.q_meas);
      started = true;
    }
    twin_nominal->step(in, out_nominal);
    twin_unit->step(in, out_unit);
    tau_prev = s.tau;
    if (s.primary.valid) {
      worst_nominal_twin =
          std::max({worst_nominal_twin, (s.primary.q - out_nominal.q).cwiseAbs().maxCoeff(),
                    (s.primary.qd - out_nominal.qd).cwiseAbs().maxCoeff(),
                    (s.primary.tau_ext - out_nominal.tau_ext).cwiseAbs().maxCoeff()});
      worst_unit_twin =
          std::max(worst_unit_twin, (s.primary.tau_ext - out_unit.tau_ext).cwiseAbs().maxCoeff());
      // The gravity compensation is the nominal's, at the estimate.
      Vec6 g_nominal, g_unit;
      const Vec6 q6 = s.primary.q.head<6>();
      ASSERT_EQ(core::computeGravity(nominal, q6, g_nominal), core::KinStatus::Ok);
      ASSERT_EQ(core::computeGravity(unit, q6, g_unit), core::KinStatus::Ok);
      g_nominal -= core::springTorques(nominal, q6);
      g_unit -= core::springTorques(unit, q6);
      worst_gravity_nominal = std::max(worst_gravity_nominal,
                                       (s.tau_gravity.head<6>() - g_nominal).cwiseAbs().maxCoeff());
      worst_gravity_unit =
          std::max(worst_gravity_unit, (s.tau_gravity.head<6>() - g_unit).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_EQ(samples, 600);
  EXPECT_LE(worst_offset_error, bound) << "q_meas - true q differs from the unit's offsets by "
                                       << worst_offset_error / kArcsec << " arcsec";
  EXPECT_LE(worst_nominal_twin, 1e-9) << "the engine's estimator is not the nominal's";
  EXPECT_GT(worst_unit_twin, 1e-3) << "an estimator on the unit would have agreed too";
  EXPECT_LE(worst_gravity_nominal, 1e-12);
  EXPECT_GT(worst_gravity_unit, 1e-3);
}

}  // namespace
}  // namespace hapticon::device
