// SPDX-License-Identifier: MIT
#include "hapticon/core/simulation/simulation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hapticon/core/simulation/plant_simulator.hpp"

namespace hapticon::core {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void checkSimulationSettings(const SimulationSettings& settings) {
  if (!(settings.rate_hz > 0.0) || !(settings.rate_hz <= 100000.0)) {
    throw std::invalid_argument("rate: expected a control rate in (0, 100000] Hz, got " +
                                num(settings.rate_hz));
  }
  if (!(settings.duration_s > 0.0) || !(settings.duration_s <= 1e6)) {
    throw std::invalid_argument("duration: expected a positive number of seconds up to 1e6, got " +
                                num(settings.duration_s));
  }
  if (settings.substeps < 1 || settings.substeps > 1000) {
    throw std::invalid_argument("substeps: expected an integer in 1..1000, got " +
                                std::to_string(settings.substeps));
  }
  const double steps = std::round(settings.duration_s * settings.rate_hz);
  if (steps < 1.0) {
    throw std::invalid_argument("duration: " + num(settings.duration_s) +
                                " s is shorter than one control period at " +
                                num(settings.rate_hz) + " Hz");
  }
  (void)makeScenario(settings.scenario, settings.seed);
}

SimulationResult runSimulation(const DeviceModel& model, const SimulationSettings& settings,
                               const SimulationSink& sink) {
  return runSimulation(model, model, settings, sink);
}

SimulationResult runSimulation(const DeviceModel& model, const DeviceModel& plant,
                               const SimulationSettings& settings, const SimulationSink& sink) {
  checkSimulationSettings(settings);
  const double steps = std::round(settings.duration_s * settings.rate_hz);
  std::unique_ptr<Scenario> scenario = makeScenario(settings.scenario, settings.seed);

  const auto started = std::chrono::steady_clock::now();
  const double T = 1.0 / settings.rate_hz;
  PlantOptions options = scenario->plantOptions();
  options.substeps = settings.substeps;
  PlantSimulator sim(plant, options);
  EncoderModel encoder(plant, settings.seed);
  scenario->configureEncoder(encoder);
  scenario->setControlPeriod(T);
  sim.reset(scenario->initialState(plant));
  const Vec7 known_offset = model.encoders.zero_offset;

  SimulationResult result;
  result.q_min = sim.state().q;
  result.q_max = sim.state().q;
  const auto n = static_cast<std::size_t>(steps);
  SimulationRow row;
  for (std::size_t k = 0; k < n; ++k) {
    // Row times are exact multiples of T (no accumulated round-off in the state's clock).
    PlantState s = sim.state();
    s.t = static_cast<double>(k) * T;
    sim.reset(s);
    row.t = s.t;
    row.qm = encoder.measure(s.q) - known_offset;
    row.tau = scenario->controllerTorque(model, row.t, row.qm);
    const PlantTruth truth = sim.truth(row.tau, scenario.get());
    if (sim.status() != KinStatus::Ok) break;
    row.q = truth.state.q;
    row.qd = truth.state.qd;
    row.qdd = truth.qdd;
    row.text = truth.tau_ext;
    result.q_min = result.q_min.cwiseMin(row.q);
    result.q_max = result.q_max.cwiseMax(row.q);
    sink(row);
    ++result.rows;
    sim.step(row.tau, T, scenario.get());
    if (sim.status() != KinStatus::Ok) break;
  }
  result.status = sim.status();
  result.failure_time = sim.failureTime();
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

SimulatedSamples simulateSamples(const DeviceModel& model, const SimulationSettings& settings) {
  SimulatedSamples s;
  s.result = runSimulation(model, settings, [&](const SimulationRow& row) {
    EstimatorInput x;
    x.t = row.t;
    x.q_meas = row.qm;
    x.tau_m = row.tau;
    s.in.push_back(x);
    s.truth.q.push_back(row.q);
    s.truth.qd.push_back(row.qd);
    s.truth.qdd.push_back(row.qdd);
  });
  return s;
}

}  // namespace hapticon::core
