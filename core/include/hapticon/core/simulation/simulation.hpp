// SPDX-License-Identifier: MIT
#pragma once
// Offline simulation of a named scenario (`hapticon-cli simulate`): the scenario's controller
// closes the loop on the encoder readings, the plant simulator integrates the truth (of the
// description, or of an as-built unit the controller does not know).
//
// Rows: one per control step k = 0 .. N-1 at t_k = k/rate, N = round(duration·rate) (so t = 0
// is the first row and the last is at duration - 1/rate). Row k holds the measurement taken at
// t_k, the torque the controller commands from it (held over [t_k, t_{k+1})), and the truth at
// t_k: state, forward-dynamics acceleration under that torque and the external torque.
//
// Threads: runSimulation runs on the calling thread; the sink is called from it, in row order.

#include <cstdint>
#include <functional>
#include <string>

#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::core {

struct SimulationSettings {
  std::string scenario = "paper";  // scenarioNames()
  double duration_s = 1.0;         // (0, 1e6] [s]
  double rate_hz = 1000.0;         // control rate (0, 100000] [Hz]
  int substeps = 10;               // RK4 sub-steps per control step, 1..1000
  std::uint64_t seed = 1;          // scenario and encoder seed
};

struct SimulationResult {
  std::size_t rows = 0;
  Vec7 q_min = Vec7::Zero();  // range of the true positions over the run [rad]
  Vec7 q_max = Vec7::Zero();
  KinStatus status = KinStatus::Ok;  // not Ok: the plant hit an invalid state and the run
  double failure_time = 0.0;         // stopped there [s]; the rows before it are valid
  double wall_time_s = 0.0;          // simulation and sink, measured with a steady clock
};

using SimulationSink = std::function<void(const SimulationRow&)>;

// Throws std::invalid_argument naming the bad setting (unknown scenario, rate, duration,
// sub-steps); nothing else.
void checkSimulationSettings(const SimulationSettings& settings);

// Throws std::invalid_argument naming the bad setting (unknown scenario, rate, duration,
// sub-steps) before simulating anything. The plant and its encoders follow `model`.
SimulationResult runSimulation(const DeviceModel& model, const SimulationSettings& settings,
                               const SimulationSink& sink);

// The same with the plant and its encoders following `plant` (an as-built unit: its encoder
// zero offsets, masses, gravity, springs, friction) while the scenario's controller knows only
// `model`. As on the engine, `model`'s encoder zero offsets come off every reading: row.qm is
// the unit's reading (true angle + the unit's offsets + accuracy error and noise) minus `model`'s
// offsets, and the controller works on it. The truth columns are the unit's.
SimulationResult runSimulation(const DeviceModel& model, const DeviceModel& plant,
                               const SimulationSettings& settings, const SimulationSink& sink);

// A simulated recording as the estimators see it: per row the inputs (t, qm, tau) and the
// truth (q, qd, qdd), for benchmark, self-tune-report and the tests.
struct SimulatedSamples {
  std::vector<EstimatorInput> in;
  EvaluationTruth truth;
  SimulationResult result;
};
// runSimulation into SimulatedSamples (the same errors).
SimulatedSamples simulateSamples(const DeviceModel& model, const SimulationSettings& settings);

}  // namespace hapticon::core
