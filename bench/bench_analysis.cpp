// Throughput of the workspace and accuracy Monte Carlo loops (configurations per second) at 1
// and 2 threads. The time is the Monte Carlo loop alone (loop_seconds: sampling, kinematics,
// accumulation), not the coverage search and result assembly that follow it.
//   hapticon_bench --benchmark_filter=Analysis

#include <benchmark/benchmark.h>

#include "hapticon/core/analysis.hpp"

namespace {

using namespace hapticon::core;

void BM_AnalysisWorkspace(benchmark::State& state) {
  const DeviceModel m;
  WorkspaceSettings s;
  s.samples = 2'000'000;
  s.threads = unsigned(state.range(0));
  s.keep = 0;
  std::uint64_t configs = 0;
  for (auto _ : state) {
    const WorkspaceResult r = runWorkspace(m, s);
    benchmark::DoNotOptimize(r.platform.volume);
    state.SetIterationTime(r.loop_seconds);
    configs += r.samples;
  }
  state.counters["configs_per_s"] =
      benchmark::Counter(double(configs), benchmark::Counter::kIsRate);
  state.counters["threads"] = double(s.threads);
}
BENCHMARK(BM_AnalysisWorkspace)->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_AnalysisAccuracy(benchmark::State& state) {
  const DeviceModel m;
  AccuracySettings s;
  s.samples = 200'000;
  s.threads = unsigned(state.range(0));
  s.keep = 0;
  std::uint64_t configs = 0;
  for (auto _ : state) {
    const AccuracyResult r = runAccuracy(m, s);
    benchmark::DoNotOptimize(r.platform.norm_mean);
    state.SetIterationTime(r.loop_seconds);
    configs += r.samples;
  }
  state.counters["configs_per_s"] =
      benchmark::Counter(double(configs), benchmark::Counter::kIsRate);
  state.counters["threads"] = double(s.threads);
}
BENCHMARK(BM_AnalysisAccuracy)->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace
