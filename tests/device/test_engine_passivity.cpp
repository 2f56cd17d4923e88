// SPDX-License-Identifier: MIT
// The engine's passivity stage on the simulated device, stepped: a wall stiffer than the
// sampled loop renders passively (K T / 2 above the handle's damping), the handle let go 2 mm
// inside it and pulled back in by a soft joint spring, with and without the environment's
// controller. The cycle allocates nothing while the controller acts.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

struct WallRun {
  double min_energy = 0.0;          // the environment port's lowest observed energy [J]
  double late_spread = 0.0;         // max - min of the true penetration over the last 0.5 s [m]
  double early_spread = 0.0;        // over 0.5 s to 1 s [m]
  double late_speed = 0.0;          // the largest true handle speed over the last 0.5 s [m/s]
  std::uint64_t active_cycles = 0;  // the controller acted
  double dissipated = 0.0;          // [J]
  bool faulted = false;
  long allocations_while_active = -1;
};

constexpr double kRate = 1000.0;

WallRun runWall(bool controller, double stiffness, int cycles) {
  const core::DeviceModel model = core::referenceDevice();
  SimDeviceOptions so;
  so.scenario = "static";
  so.rate_hz = kRate;
  so.seed = 5;
  const core::Vec7 q0 = core::makeScenario("static", 5)->initialState(model).q;
  core::HandlePose p0;
  EXPECT_EQ(core::handleForward(model, q0.head<6>(), p0), core::KinStatus::Ok);

  core::EngineOptions eo;
  eo.rate_hz = kRate;
  core::ControlParams& cp = eo.control;
  cp.spring_mode = core::SpringMode::Joint;  // holds the handle at q0, 2 mm inside the wall
  cp.joint_setpoint = q0;
  cp.joint_stiffness = (core::Vec7() << 1, 1, 1, 1, 1, 1, 0.05).finished();
  cp.joint_damping = (core::Vec7() << 0.002, 0.002, 0.002, 0.002, 0.002, 0.002, 0.001).finished();
  cp.wall_enabled = true;
  cp.wall_normal = core::Vec3(1.0, 0.0, 0.0);
  cp.wall_point = p0.position + core::Vec3(0.002, 0.0, 0.0);
  cp.wall_stiffness = stiffness;
  cp.wall_damping = 0.0;
  cp.environment_passivity.enabled = controller;
  core::Engine engine(model, std::make_unique<SimDevice>(model, so),
                      core::makeEstimator("nmkf", model, kRate), eo);
  engine.connect();
  auto sub = engine.subscribe();
  EXPECT_TRUE(engine.enableForce(true).posted());

  WallRun r;
  std::vector<double> d;
  std::vector<double> speed;
  core::TelemetrySample s;
  bool was_active = false;
  for (int k = 0; k < cycles; ++k) {
    long n = -1;
    if (r.allocations_while_active < 0 && was_active) {
      // One cycle under the allocation guard while the controller is acting.
      hapticon::test::AllocationGuard guard;
      engine.runCycles(1);
      n = guard.count();
    } else {
      engine.runCycles(1);
    }
    while (sub->pop(s)) {
      was_active = s.passivity_environment.active;
      if (n >= 0 && was_active) r.allocations_while_active = n;
      core::HandlePose pose;
      core::Mat6 J;
      if (core::handleForward(model, s.true_q.head<6>(), pose) != core::KinStatus::Ok ||
          core::handleJacobian(model, s.true_q.head<6>(), J) != core::KinStatus::Ok) {
        r.faulted = true;
        continue;
      }
      d.push_back(cp.wall_point.x() - pose.position.x());
      speed.push_back((J * s.true_qd.head<6>()).head<3>().norm());
      r.min_energy = std::min(r.min_energy, s.passivity_environment.min_energy_total);
      if (s.state == core::DeviceState::Fault) r.faulted = true;
    }
  }
  const auto spread = [&](std::size_t a, std::size_t b) {
    const auto [lo, hi] = std::minmax_element(d.begin() + long(a), d.begin() + long(b));
    return *hi - *lo;
  };
  const std::size_t n = d.size();
  r.late_spread = spread(n - n / 4, n);
  r.early_spread = spread(n / 4, n / 2);
  r.late_speed = *std::max_element(speed.begin() + long(n - n / 4), speed.end());
  const core::EngineStatus st = engine.status();
  r.active_cycles = st.passivity_environment.active_cycles;
  r.dissipated = st.passivity_environment.dissipated;
  r.faulted = r.faulted || !engine.faults().empty();
  return r;
}

void print(const char* name, double K, const WallRun& r) {
  std::printf("%s K %.0f: min E %.4f mJ, spread %.2f then %.2f um, late speed %.4f m/s, "
              "active %llu cycles, dissipated %.3f mJ%s\n",
              name, K, r.min_energy * 1e3, r.early_spread * 1e6, r.late_spread * 1e6, r.late_speed,
              static_cast<unsigned long long>(r.active_cycles), r.dissipated * 1e3,
              r.faulted ? ", fault" : "");
}

// The figures of every run are printed (docs/haptics.md quotes them); the assertions are the
// comparisons that must hold whatever the plant's details.
TEST(EnginePassivity, AStiffWallLetGoInsideWithAndWithoutTheController) {
  for (const double K : {20000.0}) {  // K T / 2 = 10 N*s/m at 1 kHz
    const WallRun on = runWall(true, K, 2000);
    const WallRun off = runWall(false, K, 2000);
    print("on ", K, on);
    print("off", K, off);
    EXPECT_GT(on.active_cycles, 0u) << K;
    EXPECT_GT(on.dissipated, 0.0) << K;
    EXPECT_EQ(on.allocations_while_active, 0) << K;
    EXPECT_EQ(off.active_cycles, 0u) << K;
    EXPECT_EQ(off.dissipated, 0.0) << K;
    // The observer sees the wall generate energy without the controller, less with it.
    EXPECT_LT(off.min_energy, 0.0) << K;
    EXPECT_GT(on.min_energy, off.min_energy) << K;
  }
}

}  // namespace
}  // namespace hapticon::device
