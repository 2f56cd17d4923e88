// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/backends.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceSample;
using core::IoStatus;
using core::Vec6;
using core::Vec7;

struct SimFixture : ::testing::Test {
  core::DeviceModel model;
  std::unique_ptr<SimDevice> sim;

  void make(const std::string& scenario = "static", double rate = 1000.0, std::uint64_t seed = 3,
            bool holder = false) {
    SimDeviceOptions o;
    o.scenario = scenario;
    o.rate_hz = rate;
    o.seed = seed;
    o.scenario_controller = holder;
    sim = std::make_unique<SimDevice>(model, o);
    ASSERT_TRUE(sim->configure().ok());
    ASSERT_TRUE(sim->activate().ok());
  }
};

TEST_F(SimFixture, FirstReadIsTheInitialStateAndEachReadAdvancesOnePeriod) {
  make("static", 2000.0);
  const core::PlantState init = core::makeScenario("static", 3)->initialState(model);
  DeviceSample s;
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_EQ(s.t, 0.0);
  ASSERT_TRUE(s.has_truth);
  EXPECT_EQ(s.truth.state.q, init.q);
  // Encoders: quantisation (19 bit) plus at most 150 arcsec of accuracy error.
  const double bound = core::degToRad(150.0 / 3600.0) + 2.0 * core::kPi / (1 << 19);
  EXPECT_LE((s.q - init.q).cwiseAbs().maxCoeff(), bound);
  for (bool v : s.valid)
    EXPECT_TRUE(v);
  for (int k = 1; k <= 20; ++k) {
    ASSERT_TRUE(sim->read(s).ok());
    EXPECT_NEAR(s.t, k / 2000.0, 1e-12);
    EXPECT_EQ(s.truth.state.t, s.t);
  }
}

TEST_F(SimFixture, WrittenTorqueActsOverTheNextStepOnly) {
  make("static");
  // Reference: the same plant stepped by hand with the torque sequence shifted by one step.
  auto world = core::makeScenario("static", 3);
  world->setControlPeriod(1e-3);
  core::PlantSimulator ref(model, world->plantOptions());
  ref.reset(world->initialState(model));
  DeviceSample s;
  ASSERT_TRUE(sim->read(s).ok());
  Vec7 tau_prev = Vec7::Zero();
  for (int k = 0; k < 30; ++k) {
    const Vec7 tau = 0.05 * Vec7::Constant(std::sin(0.3 * k));
    ASSERT_TRUE(sim->write(tau).ok());
    ASSERT_TRUE(sim->read(s).ok());
    ref.step(tau, 1e-3, world.get());
    EXPECT_EQ(s.truth.state.q, ref.state().q) << "step " << k;
    EXPECT_EQ(s.truth.state.qd, ref.state().qd) << "step " << k;
    EXPECT_EQ(sim->appliedTorque(), tau);
    tau_prev = tau;
  }
  // Without a write, the held torque goes on acting (zero-order hold).
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_EQ(sim->appliedTorque(), tau_prev);
}

TEST_F(SimFixture, DisabledDrivesRefuseWritesAndApplyNoTorque) {
  make("static");
  ASSERT_TRUE(sim->write(Vec7::Constant(0.1)).ok());
  ASSERT_TRUE(sim->deactivate().ok());
  EXPECT_EQ(sim->write(Vec7::Constant(0.1)).status, IoStatus::NotReady);
  DeviceSample s;
  ASSERT_TRUE(sim->read(s).ok());
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_EQ(sim->appliedTorque(), Vec7::Zero());
  EXPECT_EQ(sim->write(Vec7::Constant(std::nan(""))).status, IoStatus::NotReady);
  ASSERT_TRUE(sim->activate().ok());
  EXPECT_EQ(sim->write(Vec7::Constant(std::nan(""))).status, IoStatus::InvalidArgument);
  ASSERT_TRUE(sim->shutdown().ok());
  EXPECT_EQ(sim->read(s).status, IoStatus::NotReady);
}

// The truth of the paper scenario satisfies the equation of motion exactly: no springs,
// friction or end stops there, so B qdd + C qd + G = tau + tau_ext.
TEST_F(SimFixture, CompletedTruthSatisfiesTheEquationOfMotion) {
  make("paper", 1000.0, 5, /*holder=*/true);
  DeviceSample s;
  core::DynamicsWorkspace ws;
  double max_wrench = 0.0;
  ASSERT_TRUE(sim->read(s).ok());
  for (int k = 0; k < 200; ++k) {
    const Vec7 tau = 0.02 * Vec7::Constant(std::cos(0.05 * k));
    ASSERT_TRUE(sim->write(tau).ok());
    sim->completeTruth(tau, s.truth);
    const Vec6 q = s.truth.state.q.head<6>();
    const Vec6 qd = s.truth.state.qd.head<6>();
    ASSERT_EQ(core::computeDynamics(model, q, qd, ws), core::KinStatus::Ok);
    const Vec6 lhs = ws.terms.B * s.truth.qdd.head<6>() + ws.terms.Cqd + ws.terms.G;
    const Vec6 rhs = tau.head<6>() + s.truth.tau_ext;
    EXPECT_LT((lhs - rhs).norm(), 1e-9 * (1.0 + rhs.norm())) << "step " << k;
    max_wrench = std::max(max_wrench, s.truth.wrench.norm());
    ASSERT_TRUE(sim->read(s).ok());
  }
  // The paper's wrench is really there: tau_ext is not only the holder's torque.
  EXPECT_GT(max_wrench, 1.0);
}

TEST_F(SimFixture, FaultInjection) {
  make("static");
  DeviceSample s, prev;
  ASSERT_TRUE(sim->read(prev).ok());

  sim->inject(SimFault::NaN, 2);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_TRUE(std::isnan(s.q(2)));
  EXPECT_TRUE(std::isfinite(s.q(1)));
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_TRUE(s.q.allFinite());  // one cycle only

  sim->inject(SimFault::Inf, 4, 0.0, 2);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_TRUE(std::isinf(s.q(4)));
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_TRUE(std::isinf(s.q(4)));
  ASSERT_TRUE(sim->read(prev).ok());
  EXPECT_TRUE(prev.q.allFinite());

  sim->inject(SimFault::Jump, 1, 0.3);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_NEAR(s.q(1) - prev.q(1), 0.3, 1e-3);

  ASSERT_TRUE(sim->read(prev).ok());
  sim->inject(SimFault::Stale, 0, 0.0, 2);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_EQ(s.t, prev.t);
  EXPECT_EQ(s.q, prev.q);
  EXPECT_GT(s.truth.state.t, prev.t);  // the plant moved on underneath
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_EQ(s.t, prev.t);

  sim->inject(SimFault::Missing, 0, 0.0, 1);
  EXPECT_EQ(sim->read(s).status, IoStatus::NoData);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_NEAR(s.t - prev.t, 4e-3, 1e-12);

  sim->inject(SimFault::InvalidJoint, 6);
  ASSERT_TRUE(sim->read(s).ok());
  EXPECT_FALSE(s.valid[6]);
  EXPECT_TRUE(s.valid[5]);
}

TEST_F(SimFixture, SameSeedSameMeasurementsOtherSeedOtherNoise) {
  auto run = [&](std::uint64_t seed) {
    make("paper", 1000.0, seed);
    DeviceSample s;
    Vec7 sum = Vec7::Zero();
    for (int k = 0; k < 50; ++k) {
      EXPECT_TRUE(sim->read(s).ok());
      sum += s.q;
    }
    return sum;
  };
  const Vec7 a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a, b);
  EXPECT_GT((a - c).norm(), 1e-3);  // sigma = 0.1 rad noise differs
  // Reconnecting replays the same run.
  make("paper", 1000.0, 11);
  DeviceSample s;
  Vec7 sum = Vec7::Zero();
  for (int k = 0; k < 50; ++k) {
    ASSERT_TRUE(sim->read(s).ok());
    sum += s.q;
  }
  ASSERT_TRUE(sim->configure().ok());
  Vec7 again = Vec7::Zero();
  for (int k = 0; k < 50; ++k) {
    ASSERT_TRUE(sim->read(s).ok());
    again += s.q;
  }
  EXPECT_EQ(sum, again);
}

TEST(SimBackendRegistry, CreatesByNameAndRejectsBadConfigurations) {
  registerBuiltinBackends();
  registerBuiltinBackends();  // harmless twice
  const auto names = core::deviceBackendNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "sim"), names.end());
  core::DeviceModel model;
  core::DeviceBackendConfig cfg;
  cfg.rate_hz = 2000.0;
  cfg.seed = 9;
  cfg.options["scenario"] = "operator";
  cfg.options["substeps"] = "4";
  auto dev = core::makeDeviceBackend("sim", model, cfg);
  ASSERT_NE(dev, nullptr);
  EXPECT_EQ(dev->name(), "sim");
  EXPECT_EQ(dev->rateHz(), 2000.0);
  EXPECT_TRUE(dev->simulated());
  auto* sim = dynamic_cast<SimDevice*>(dev.get());
  ASSERT_NE(sim, nullptr);
  EXPECT_EQ(sim->options().scenario, "operator");
  ASSERT_TRUE(sim->options().plant.has_value());
  EXPECT_EQ(sim->options().plant->substeps, 4);

  try {
    core::makeDeviceBackend("warp-drive", model, cfg);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown device backend 'warp-drive'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sim"), std::string::npos);
  }
  cfg.options["colour"] = "red";
  EXPECT_THROW(core::makeDeviceBackend("sim", model, cfg), std::invalid_argument);
  cfg.options.erase("colour");
  cfg.options["substeps"] = "0";
  EXPECT_THROW(core::makeDeviceBackend("sim", model, cfg), std::invalid_argument);
  cfg.options["substeps"] = "10";
  cfg.options["scenario"] = "moon";
  EXPECT_THROW(core::makeDeviceBackend("sim", model, cfg), std::invalid_argument);
  cfg.options["scenario"] = "static";
  cfg.rate_hz = -1.0;
  EXPECT_THROW(core::makeDeviceBackend("sim", model, cfg), std::invalid_argument);
}

}  // namespace
}  // namespace hapticon::device
