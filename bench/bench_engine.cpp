// SPDX-License-Identifier: MIT
// Cost of one engine cycle with the simulated device, in stepped mode (Engine::runCycles(1) on
// the benchmark's thread, no sleeping): read (one plant step of 1/rate with the sub-steps of RK4
// at 10 kHz), safety, the primary estimator, handle kinematics, control law, write, the truth and
// telemetry. What the worker spends per cycle in `hapticon-cli run --device sim`, without the
// wait; the real-time figures (deadline misses, jitter) are `run`'s own report:
//   hapticon-cli run --device sim --rate 4000 --duration 10
//   hapticon_bench --benchmark_filter=Engine

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace {

using namespace hapticon;

// state.range(0): rate [Hz]; state.range(1): 0 = `static` held by the engine's control law
// (gravity compensation and the soft joint spring of `run --enable-force`), 1 = `operator` (the
// hand's wrench and pose at every RK4 stage; the scenario's own controller renders the floor and
// the engine writes zero torque), as `run --scenario operator`. (`paper` is not used: its 0.1 rad
// measurement noise trips the velocity check within two cycles, see docs/engine-results.md.)
void BM_EngineCycleSim(benchmark::State& state) {
  const core::DeviceModel m;
  const double rate = double(state.range(0));
  const bool op = state.range(1) == 1;
  device::SimDeviceOptions so;
  so.scenario = op ? "operator" : "static";
  so.rate_hz = rate;
  so.seed = 1;
  so.scenario_controller = op;
  core::EngineOptions eo;
  eo.rate_hz = rate;
  if (!op) {
    eo.control.spring_mode = core::SpringMode::Joint;
    eo.control.joint_setpoint = core::makeScenario("static", 1)->initialState(m).q;
    eo.control.joint_stiffness = core::Vec7::Constant(1.0);
    eo.control.joint_stiffness(6) = 0.05;
    eo.control.joint_damping = core::Vec7::Constant(0.02);
    eo.control.joint_damping(6) = 0.001;
  }
  auto make = [&] {
    auto e = std::make_unique<core::Engine>(m, std::make_unique<device::SimDevice>(m, so),
                                            core::makeEstimator("nmkf", m, rate), eo);
    e->connect();
    if (!op) e->enableForce(true);
    e->runCycles(1);
    return e;
  };
  std::unique_ptr<core::Engine> engine = make();
  std::uint64_t n = 0;
  for (auto _ : state) {
    engine->runCycles(1);
    // A fresh engine every 60 s of simulated time (keep every benchmark's state within the
    // first minute, as the tests see it).
    if (++n == static_cast<std::uint64_t>(60.0 * rate)) {
      state.PauseTiming();
      n = 0;
      engine = make();
      state.ResumeTiming();
    }
  }
  const core::EngineStatus st = engine->status();
  if (st.state != core::DeviceState::Enabled) state.SkipWithError("the device left 'enabled'");
  state.counters["period_us"] = 1e6 / rate;
  state.counters["cycles_per_s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EngineCycleSim)
    ->ArgNames({"rate", "operator"})
    ->Args({1000, 0})
    ->Args({4000, 0})
    ->Args({4000, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
