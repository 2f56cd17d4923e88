// SPDX-License-Identifier: MIT
// Throughput of the workspace and accuracy Monte Carlo loops (configurations per second) at 1
// and 2 threads, and the delta kinematics the workspace loop runs per sample. The Monte Carlo
// time is the loop alone (loop_seconds: sampling, kinematics, accumulation), not the coverage
// search and result assembly that follow it; configs_per_cpu_s divides by the CPU time the
// workers' threads actually got (loop_cpu_seconds), the rate per core on a shared machine.
//   hapticon_bench --benchmark_filter=Analysis

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace {

using namespace hapticon::core;

void addCounters(benchmark::State& state, std::uint64_t configs, double cpu_seconds,
                 unsigned threads) {
  state.counters["configs_per_s"] =
      benchmark::Counter(double(configs), benchmark::Counter::kIsRate);
  state.counters["configs_per_cpu_s"] = cpu_seconds > 0.0 ? double(configs) / cpu_seconds : 0.0;
  state.counters["threads"] = double(threads);
}

void BM_AnalysisWorkspace(benchmark::State& state) {
  const DeviceModel m;
  WorkspaceSettings s;
  s.samples = 2'000'000;
  s.threads = unsigned(state.range(0));
  s.keep = 0;
  std::uint64_t configs = 0;
  double cpu = 0.0;
  for (auto _ : state) {
    const WorkspaceResult r = runWorkspace(m, s);
    benchmark::DoNotOptimize(r.platform.reach.volume.value);
    state.SetIterationTime(r.loop_seconds);
    configs += r.samples;
    cpu += r.loop_cpu_seconds;
  }
  addCounters(state, configs, cpu, s.threads);
}
BENCHMARK(BM_AnalysisWorkspace)->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_AnalysisAccuracy(benchmark::State& state) {
  const DeviceModel m;
  AccuracySettings s;
  s.samples = 200'000;
  s.threads = unsigned(state.range(0));
  s.keep = 0;
  std::uint64_t configs = 0;
  double cpu = 0.0;
  for (auto _ : state) {
    const AccuracyResult r = runAccuracy(m, s);
    benchmark::DoNotOptimize(r.platform.norm_mean);
    state.SetIterationTime(r.loop_seconds);
    configs += r.samples;
    cpu += r.loop_cpu_seconds;
  }
  addCounters(state, configs, cpu, s.threads);
}
BENCHMARK(BM_AnalysisAccuracy)->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond);

// The workspace loop's per-sample kinematics, the library's deltaState against the analysis'
// specialised copy (detail::FastKinematics), over the same 4096 shoulder triples.
std::vector<Vec3> shoulderAngles() {
  const DeviceModel m;
  std::mt19937_64 g(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> t(4096);
  for (Vec3& v : t) {
    for (int i = 0; i < 3; ++i)
      v[i] = m.limits.lower[i] + (m.limits.upper[i] - m.limits.lower[i]) * u(g);
  }
  return t;
}

void BM_AnalysisDeltaStateLibrary(benchmark::State& state) {
  const DeviceModel m;
  const std::vector<Vec3> t = shoulderAngles();
  DeltaState s;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(deltaState(m, t[i], s));
    benchmark::DoNotOptimize(s.cond);
    i = (i + 1) & 4095;
  }
}
BENCHMARK(BM_AnalysisDeltaStateLibrary);

void BM_AnalysisDeltaFastCopy(benchmark::State& state) {
  const DeviceModel m;
  const detail::FastKinematics fk(m);
  const std::vector<Vec3> t = shoulderAngles();
  Vec3 p;
  double cond = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fk.delta(t[i], p, cond));
    benchmark::DoNotOptimize(cond);
    i = (i + 1) & 4095;
  }
}
BENCHMARK(BM_AnalysisDeltaFastCopy);

}  // namespace
