// SPDX-License-Identifier: MIT
// Cost of one estimator step (all 7 joints: six in the filter, the gripper by its per-joint
// filter) on the reference device, at 1 kHz, on a moving configuration so the nmkf's
// dynamics are evaluated at a new point every step. EstimatorStep/NAME is the estimator as the
// engine runs it in real time: self-tuning on, asynchronous (the searches belong to the tuning
// thread; here none runs, so the step pays only for recording its window and the hand-over);
// EstimatorStepFixed/NAME the same filter with adapt = 0, the baseline in the same run.
//   build-*/bench/hapticon_bench --benchmark_filter=Estimator

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hc = hapticon::core;

namespace {

std::vector<hc::EstimatorInput> inputs() {
  std::vector<hc::EstimatorInput> in(4096);
  for (std::size_t k = 0; k < in.size(); ++k) {
    const double t = double(k) * 1e-3;
    for (int j = 0; j < 7; ++j) {
      in[k].q_meas(j) = 0.2 + 0.2 * std::sin(2 * hc::kPi * (0.5 + 0.2 * j) * t + j);
      in[k].tau_m(j) = 0.05 * std::cos(2 * hc::kPi * 1.3 * t + j);
    }
    in[k].t = t;
  }
  return in;
}

void estimatorStep(benchmark::State& state, const std::string& name, bool fixed) {
  static const hc::DeviceModel model = hc::referenceDevice();
  static const std::vector<hc::EstimatorInput> in = inputs();
  auto e = fixed ? hc::makeFixedEstimator(name, model, 1000.0)
                 : hc::makeEstimator(name, model, 1000.0);
  e->setAsyncTuning(true);
  hc::EstimatorOutput out;
  std::size_t k = 0;
  for (auto _ : state) {
    e->step(in[k], out);
    benchmark::DoNotOptimize(out.qdd.data());
    benchmark::ClobberMemory();
    if (++k == in.size()) k = 0;
  }
}

const bool registered = [] {
  for (const std::string& name : hc::estimatorNames()) {
    benchmark::RegisterBenchmark(("EstimatorStep/" + name).c_str(), estimatorStep, name, false);
    benchmark::RegisterBenchmark(("EstimatorStepFixed/" + name).c_str(), estimatorStep, name,
                                 true);
  }
  return true;
}();

}  // namespace
