// SPDX-License-Identifier: MIT
// Calibration (docs/calibration.md): the gravity regressor against the dynamics, and the whole
// sequence run on as-built units in the plant simulator, judged against the units' true values.

#include <gtest/gtest.h>

#include <random>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/calibration/gravity_model.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"

namespace hapticon::core {
namespace {

constexpr double kArcsec = kPi / (180.0 * 3600.0);

Vec6 randomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> d(-0.6, 1.2), w(-1.4, 1.4);
  return (Vec6() << d(rng), d(rng), d(rng), w(rng), w(rng), w(rng)).finished();
}

// The static load from the dynamics, the reference the regressor is checked against.
Vec6 dynamicsLoad(const DeviceModel& m, const Vec6& q) {
  Vec6 G;
  EXPECT_EQ(computeGravity(m, q, G), KinStatus::Ok);
  return G - springTorques(m, q);
}

DeviceModel withSprings(DeviceModel m) {
  m.springs.enabled = true;
  m.springs.stiffness = {0.12, 0.09, 0.15};
  m.springs.rest_angle = {0.3, -0.2, 0.5};
  return m;
}

TEST(GravityModel, RegressorReproducesTheDynamicsGravityAndSprings) {
  std::mt19937_64 rng(7);
  for (const DeviceModel& m : {DeviceModel{}, withSprings(makeAsBuiltUnit(DeviceModel{}, 3))}) {
    const GravityVec pi = gravityParameters(m);
    for (int k = 0; k < 50; ++k) {
      const Vec6 q = randomPose(rng);
      GravityRegressor Y;
      Vec3 p;
      if (deltaForward(m, q.head<3>(), p) != KinStatus::Ok) continue;
      ASSERT_EQ(gravityRegressor(m, m.gravity.g, q, Y), KinStatus::Ok);
      const Vec6 expected = dynamicsLoad(m, q);
      EXPECT_LT((Y * pi - expected).cwiseAbs().maxCoeff(), 1e-12) << "pose " << k;
    }
  }
}

TEST(GravityModel, RegressorIsTheGradientOfThePotential) {
  // Independent of computeGravity: central differences of the potential energy.
  const DeviceModel m = makeAsBuiltUnit(DeviceModel{}, 11);
  std::mt19937_64 rng(3);
  const GravityVec pi = gravityParameters(m);
  for (int k = 0; k < 20; ++k) {
    const Vec6 q = randomPose(rng);
    GravityRegressor Y;
    if (gravityRegressor(m, m.gravity.g, q, Y) != KinStatus::Ok) continue;
    const Vec6 G = Y * pi;
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-6;
      Vec6 qp = q, qm = q;
      qp(j) += h;
      qm(j) -= h;
      double vp = 0, vm = 0;
      ASSERT_EQ(potentialEnergy(m, qp, vp), KinStatus::Ok);
      ASSERT_EQ(potentialEnergy(m, qm, vm), KinStatus::Ok);
      EXPECT_NEAR(G(j), (vp - vm) / (2 * h), 1e-7) << "pose " << k << " joint " << j + 1;
    }
  }
}

TEST(GravityModel, AppliedParametersReproduceTheUnit) {
  const DeviceModel nominal = withSprings(DeviceModel{});
  const DeviceModel unit = withSprings(makeAsBuiltUnit(DeviceModel{}, 5));
  DeviceModel applied = nominal;
  ASSERT_EQ(applyGravityParameters(applied, gravityParameters(unit), unit.gravity.g, true), nullptr);
  std::mt19937_64 rng(9);
  for (int k = 0; k < 30; ++k) {
    const Vec6 q = randomPose(rng);
    Vec3 p;
    if (deltaForward(unit, q.head<3>(), p) != KinStatus::Ok) continue;
    EXPECT_LT((dynamicsLoad(applied, q) - dynamicsLoad(unit, q)).cwiseAbs().maxCoeff(), 1e-12);
  }
  // A mass model that needs a negative platform mass is refused with the reason.
  GravityVec pi = gravityParameters(unit);
  pi(kGpMass) = 0.01;
  DeviceModel bad = nominal;
  EXPECT_NE(applyGravityParameters(bad, pi, unit.gravity.g, true), nullptr);
}

TEST(CalibrationSettings, StepsParseAndBadInputIsNamed) {
  const CalibrationSteps s = parseCalibrationSteps("homing,check");
  EXPECT_TRUE(s.homing);
  EXPECT_FALSE(s.gravity);
  EXPECT_TRUE(s.check);
  EXPECT_EQ(toString(s), "homing,check");
  try {
    parseCalibrationSteps("homing,gravty");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gravty"), std::string::npos);
  }
  CalibrationSettings bad;
  bad.gravity_poses = 5;
  EXPECT_NE(validate(bad), nullptr);
}

// Runs a program against a unit in the plant simulator, as the engine would: readings with the
// engine's description's offsets removed, the true rates standing in for the estimate.
void runProgram(CalibrationProgram& prog, const DeviceModel& engine_model, const DeviceModel& unit,
                std::uint64_t seed) {
  PlantSimulator plant(unit, PlantOptions{});
  PlantState s0;
  s0.q(6) = 0.5 * (unit.limits.lower(6) + unit.limits.upper(6));
  plant.reset(s0);
  EncoderModel enc(unit, seed);
  const double dt = 1e-3;
  Vec7 tau = Vec7::Zero();
  ProgramInput in;
  in.dt = dt;
  in.qd_valid = true;
  for (int k = 0; k < 200000; ++k) {
    in.t = plant.state().t;
    in.q = enc.measure(plant.state().q) - engine_model.encoders.zero_offset;
    in.qd = plant.state().qd;
    const ProgramState st = prog.step(in, tau);
    if (st == ProgramState::Done || st == ProgramState::Aborted) return;
    plant.step(tau, dt, nullptr);
    ASSERT_EQ(plant.status(), KinStatus::Ok);
  }
  FAIL() << "the program did not finish: phase " << prog.phase() << ", progress " << prog.progress();
}

// The residual holding torque of a description against the unit's true one over random poses.
double residualRms(const DeviceModel& model, const DeviceModel& unit, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double s = 0.0;
  int n = 0;
  for (int k = 0; k < 200; ++k) {
    const Vec6 q = randomPose(rng);
    Vec3 p;
    if (deltaForward(unit, q.head<3>(), p) != KinStatus::Ok) continue;
    s += (dynamicsLoad(model, q) - dynamicsLoad(unit, q)).squaredNorm();
    ++n;
  }
  return std::sqrt(s / n);
}

TEST(Calibration, FindsTheZerosGravityAndFrictionOfAnAsBuiltUnit) {
  const DeviceModel nominal;
  DeviceModel unit = makeAsBuiltUnit(nominal, 1);
  unit.encoders.accuracy_arcsec = 0.0;  // the method's own error (the accuracy error: below)
  CalibrationSettings settings;
  settings.seed = 4;
  CalibrationProgram prog(nominal, settings, 1000.0);
  runProgram(prog, nominal, unit, 2);
  ASSERT_EQ(prog.state(), ProgramState::Done) << prog.abortReason();
  EXPECT_LT(prog.duration(), 90.0);
  const CalibrationResult r = identifyCalibration(nominal, prog);
  for (const std::string& f : r.failures)
    ADD_FAILURE() << f;
  for (int j = 0; j < kAllJoints; ++j)
    EXPECT_LT(std::abs(r.offsets.offset(j) - unit.encoders.zero_offset(j)), 10 * kArcsec)
        << "joint " << j + 1 << ": " << (r.offsets.offset(j) - unit.encoders.zero_offset(j)) / kArcsec
        << " arcsec";
  const double before = residualRms(nominal, unit, 5);
  const double after = residualRms(r.calibrated, unit, 5);
  EXPECT_LT(after / before, 0.05) << "before " << before << " after " << after;
  EXPECT_LT(std::abs(r.gravity.tilt_deg - radToDeg(std::acos(
                unit.gravity.g.normalized().dot(nominal.gravity.g.normalized())))), 0.1);
  for (int j = 0; j < kAllJoints; ++j) {
    EXPECT_NEAR(r.friction.coulomb(j), unit.friction.coulomb(j),
                0.15 * unit.friction.coulomb(j) + 1e-4) << "joint " << j + 1;
    EXPECT_NEAR(r.friction.viscous(j), unit.friction.viscous(j),
                0.15 * unit.friction.viscous(j) + 1e-4) << "joint " << j + 1;
  }
}

}  // namespace
}  // namespace hapticon::core
