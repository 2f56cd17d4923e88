// SPDX-License-Identifier: MIT
// Cost of the plant simulator: one control step (RK4 with K sub-steps, the paper's wrench at
// every stage), one full `simulate` row (encoder, scenario controller, truth, step), the encoder
// and the CSV writer. The end-to-end figure is `simulate`'s own wall-time report:
//   hapticon-cli simulate --scenario paper --duration 60 --seed 1 --out /tmp/paper.csv
//   hapticon_bench --benchmark_filter=Simulator

#include <benchmark/benchmark.h>

#include <filesystem>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/simulation.hpp"

namespace {

using namespace hapticon::core;

PlantState start() {
  PlantState s;
  s.q << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.26;
  return s;
}

// One control step of 1 ms with state.range(0) RK4 sub-steps, under the `paper` world and the
// gravity torque of the start configuration; the state is reset every 200 steps so that the
// device stays in its workspace.
void BM_SimulatorStepPaper(benchmark::State& state) {
  const DeviceModel m;
  auto world = makeScenario("paper", 1);
  PlantOptions o = world->plantOptions();
  o.substeps = int(state.range(0));
  PlantSimulator sim(m, o);
  sim.reset(start());
  Vec6 G;
  computeGravity(m, start().q.head<6>(), G);
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = G;
  int n = 0;
  for (auto _ : state) {
    sim.step(tau, 1e-3, world.get());
    benchmark::DoNotOptimize(sim.state().q.data());
    if (++n == 200) {
      n = 0;
      sim.reset(start());
    }
  }
  state.counters["substeps"] = double(o.substeps);
  state.counters["x_real_time"] =
      benchmark::Counter(double(state.iterations()) * 1e-3, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorStepPaper)->Arg(10)->Arg(4)->Arg(1)->Unit(benchmark::kMicrosecond);

// The same for the operator's hand (pose and Jacobian of the handle at every stage).
void BM_SimulatorStepOperator(benchmark::State& state) {
  const DeviceModel m;
  auto world = makeScenario("operator", 1);
  PlantSimulator sim(m, world->plantOptions());
  sim.reset(start());
  Vec6 G;
  computeGravity(m, start().q.head<6>(), G);
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = G;
  int n = 0;
  for (auto _ : state) {
    sim.step(tau, 1e-3, world.get());
    benchmark::DoNotOptimize(sim.state().q.data());
    if (++n == 200) {
      n = 0;
      sim.reset(start());
    }
  }
}
BENCHMARK(BM_SimulatorStepOperator)->Unit(benchmark::kMicrosecond);

// A whole `paper` run of 1 s without file output (rows collected into a checksum): the cost
// per row of runSimulation, i.e. what `simulate` spends besides the CSV.
void BM_SimulatorRunPaperOneSecond(benchmark::State& state) {
  const DeviceModel m;
  SimulationSettings s;
  s.scenario = "paper";
  s.duration_s = 1.0;
  for (auto _ : state) {
    double sum = 0.0;
    const SimulationResult r =
        runSimulation(m, s, [&sum](const SimulationRow& row) { sum += row.qdd(0); });
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(r.rows);
  }
  state.counters["x_real_time"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorRunPaperOneSecond)->Unit(benchmark::kMillisecond);

// The same run with every row formatted into a CSV file on the calling thread: one whole
// `simulate` step (encoder, controller, truth, RK4 step, the row's 42 fields). `simulate` itself
// formats and writes on a second thread, so its wall time is close to the run above when two
// cores are free.
void BM_SimulatorRunPaperOneSecondCsv(benchmark::State& state) {
  const DeviceModel m;
  SimulationSettings s;
  s.scenario = "paper";
  s.duration_s = 1.0;
  const auto path = (std::filesystem::temp_directory_path() / "hapticon_bench_run.csv").string();
  for (auto _ : state) {
    CsvWriter w(path, simulationCsvColumns(), std::size_t(4) << 20);
    const SimulationResult r =
        runSimulation(m, s, [&w](const SimulationRow& row) { w.writeRow(row); });
    w.close();
    benchmark::DoNotOptimize(r.rows);
  }
  std::filesystem::remove(path);
  state.counters["x_real_time"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorRunPaperOneSecondCsv)->Unit(benchmark::kMillisecond);

void BM_SimulatorEncoderMeasure(benchmark::State& state) {
  const DeviceModel m;
  EncoderModel enc(m, 1);
  enc.setNoiseStd(0.1);
  Vec7 q = start().q;
  for (auto _ : state) {
    q(0) += 1e-7;
    benchmark::DoNotOptimize(enc.measure(q).data());
  }
}
BENCHMARK(BM_SimulatorEncoderMeasure);

// One 43-column row through the CSV writer into a file.
void BM_SimulatorCsvRow(benchmark::State& state) {
  const auto path = (std::filesystem::temp_directory_path() / "hapticon_bench_rows.csv").string();
  CsvWriter w(path, simulationCsvColumns(), std::size_t(4) << 20);
  SimulationRow row;
  row.q = start().q;
  row.qm = row.q * 1.000001;
  row.tau.setConstant(0.123456789);
  row.qd.setConstant(-1.987654321);
  row.qdd.setConstant(1234.56789);
  row.text.setConstant(0.0421);
  for (auto _ : state) {
    row.t += 1e-3;
    w.writeRow(row);
  }
  w.close();
  std::filesystem::remove(path);
}
BENCHMARK(BM_SimulatorCsvRow);

}  // namespace
