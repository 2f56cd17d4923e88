// SPDX-License-Identifier: MIT
// The engine and the estimators' self-tuning (docs/estimators.md, "Self-tuning"): in real-time
// mode the searches run on the tuning thread, never on the worker, and their results are
// applied; free run is synchronous and gives exactly the estimates of an offline run over the
// same samples; force output holds the adaptation unless allowed; the release command; and
// replacing or destroying estimators while the tuning thread runs their search.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "wait_for.hpp"

namespace hapticon::core {
namespace {

const Vec7 kHome = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.26).finished();
constexpr double kRate = 1000.0;

// A simulated device whose joints follow slow sines of different frequencies, read through a
// 19-bit encoder; it ignores the torque. Enough motion for a search to have something to fit.
class SineDevice final : public DeviceIo {
 public:
  std::string_view name() const override { return "sine"; }
  double rateHz() const override { return kRate; }
  bool simulated() const override { return true; }
  IoResult configure() override {
    k_ = 0;
    return IoResult::success();
  }
  IoResult activate() override { return IoResult::success(); }
  IoResult deactivate() override { return IoResult::success(); }
  IoResult shutdown() override { return IoResult::success(); }
  IoResult read(DeviceSample& s) override {
    const double t = double(k_++) / kRate;
    const double lsb = 2.0 * kPi / double(1 << 19);
    for (int j = 0; j < kAllJoints; ++j) {
      const double q = kHome(j) + 0.05 * std::sin(2.0 * kPi * (0.4 + 0.15 * j) * t + j);
      s.q(j) = lsb * std::round(q / lsb);
    }
    s.t = t;
    s.valid.fill(true);
    s.has_truth = false;
    return IoResult::success();
  }
  IoResult write(const Vec7&) override { return IoResult::success(); }

 private:
  std::uint64_t k_ = 0;
};

// What a RecordingEstimator saw, shared with the test so that it outlives the estimator.
struct Probe {
  std::mutex mutex;
  std::vector<std::thread::id> search_threads;  // threads that called runPendingTune
  std::thread::id step_thread;
  std::atomic<int> searches{0};  // runPendingTune calls that ran a search
  std::atomic<bool> in_search{false};
  std::atomic<bool> gate_open{true};  // closed: runPendingTune waits until the test opens it
  std::atomic<bool> destroyed{false};
  std::atomic<bool> destroyed_during_search{false};
  std::atomic<bool> async{false};
  // Inputs and outputs of the first `capacity` steps (free-run test).
  std::size_t capacity = 0;
  bool has_reset = false;
  Vec7 reset_q = Vec7::Zero();
  std::vector<EstimatorInput> inputs;
  std::vector<EstimatorOutput> outputs;
};

// A real estimator behind the interface, recording which thread does what.
class RecordingEstimator final : public Estimator {
 public:
  RecordingEstimator(std::unique_ptr<Estimator> inner, std::shared_ptr<Probe> probe)
      : inner_(std::move(inner)), probe_(std::move(probe)) {
    probe_->inputs.reserve(probe_->capacity);
    probe_->outputs.reserve(probe_->capacity);
  }
  ~RecordingEstimator() override {
    if (probe_->in_search.load()) probe_->destroyed_during_search = true;
    probe_->destroyed = true;
  }
  std::string_view name() const override { return inner_->name(); }
  const std::vector<ParameterInfo>& parameters() const override { return inner_->parameters(); }
  double parameterAt(std::size_t i) const noexcept override { return inner_->parameterAt(i); }
  bool setParameterAt(std::size_t i, double v) noexcept override {
    return inner_->setParameterAt(i, v);
  }
  void reset(const Vec7& q0) override {
    if (!probe_->has_reset) {
      probe_->has_reset = true;
      probe_->reset_q = q0;
    }
    inner_->reset(q0);
  }
  void step(const EstimatorInput& in, EstimatorOutput& out) override {
    if (probe_->step_thread == std::thread::id()) probe_->step_thread = std::this_thread::get_id();
    inner_->step(in, out);
    if (probe_->inputs.size() < probe_->capacity) {
      probe_->inputs.push_back(in);
      probe_->outputs.push_back(out);
    }
  }
  bool pinnedAt(std::size_t i) const noexcept override { return inner_->pinnedAt(i); }
  void releaseParameterAt(std::size_t i) noexcept override { inner_->releaseParameterAt(i); }
  void holdAdaptation(bool hold) override { inner_->holdAdaptation(hold); }
  SelfTuneStatus selfTuneStatus() const override { return inner_->selfTuneStatus(); }
  void setAsyncTuning(bool async) override {
    probe_->async = async;
    inner_->setAsyncTuning(async);
  }
  bool runPendingTune() override {
    probe_->in_search = true;
    {
      std::lock_guard lock(probe_->mutex);
      probe_->search_threads.push_back(std::this_thread::get_id());
    }
    while (!probe_->gate_open.load())
      std::this_thread::yield();
    const bool ran = inner_->runPendingTune();
    if (ran) ++probe_->searches;
    probe_->in_search = false;
    return ran;
  }

 private:
  std::unique_ptr<Estimator> inner_;
  std::shared_ptr<Probe> probe_;
};

class EngineSelfTune : public ::testing::Test {
 protected:
  std::unique_ptr<Estimator> recording(const std::string& name, std::shared_ptr<Probe> probe) {
    return std::make_unique<RecordingEstimator>(makeEstimator(name, model, kRate),
                                                std::move(probe));
  }
  std::unique_ptr<Engine> makeEngine(std::unique_ptr<Estimator> primary, EngineOptions eo = {}) {
    eo.rate_hz = kRate;
    eo.try_realtime = false;
    eo.lock_memory = false;
    auto e =
        std::make_unique<Engine>(model, std::make_unique<SineDevice>(), std::move(primary), eo);
    e->connect();
    return e;
  }
  // Polls the engine's telemetry until pred(sample) holds, for at most `bound` samples.
  template <typename Pred>
  static bool waitForSample(TelemetrySubscription& sub, Pred pred, std::uint64_t bound) {
    std::uint64_t seen = 0;
    bool hit = false;
    while (!hit && seen < bound) {
      seen += sub.drain([&](const TelemetrySample& s) { hit = hit || pred(s); });
      std::this_thread::yield();
    }
    return hit;
  }
  // Stepped cycles with the telemetry drained as they go (a ring holds 2048 samples); returns
  // the newest sample.
  static TelemetrySample runDrained(Engine& engine, TelemetrySubscription& sub, int cycles) {
    TelemetrySample s, last;
    for (int done = 0; done < cycles; done += 500) {
      engine.runCycles(static_cast<std::uint64_t>(std::min(500, cycles - done)));
      while (sub.pop(s))
        last = s;
    }
    return last;
  }
  // Results applied by the step at device time t_last [s] of a synchronous self-tuning that
  // records from t_first on, by its documented schedule (docs/estimators.md, "Self-tuning"):
  // windows of 2 s of samples, each result applied 1 s after its window's last sample.
  static std::uint32_t tunesBy(double t_first, double t_last) {
    constexpr double kWindow = 2.0, kDelay = 1.0, kDt = 1.0 / kRate;
    std::uint32_t n = 0;
    while (t_first + (n + 1) * kWindow - kDt + kDelay <= t_last + 0.5 * kDt)
      ++n;
    return n;
  }
  static double valueOf(const EstimatorSelfTune& st, const std::string& key) {
    for (std::size_t i = 0; i < st.schema.size(); ++i) {
      if (st.schema[i].key == key) return st.values[i];
    }
    return NAN;
  }
  static bool pinnedOf(const EstimatorSelfTune& st, const std::string& key) {
    for (std::size_t i = 0; i < st.schema.size(); ++i) {
      if (st.schema[i].key == key) return st.pinned[i];
    }
    return false;
  }

  DeviceModel model;
};

TEST_F(EngineSelfTune, RealTimeSearchesRunOnTheTuningThreadAndTheirResultsAreApplied) {
  auto probe = std::make_shared<Probe>();
  auto cmp_probe = std::make_shared<Probe>();
  auto engine = makeEngine(recording("ti-kf", probe));
  ASSERT_TRUE(engine->setComparisonEstimator(0, recording("kf-pll", cmp_probe)).posted());
  auto sub = engine->subscribe();
  engine->start();
  EXPECT_TRUE(engine->status().tuning_thread);
  // The first result is due 3 s of device time after the start (a 2 s window, applied 1 s
  // after it closed): generous bound of 60 s of samples.
  const bool tuned = waitForSample(
      *sub, [](const TelemetrySample& s) { return s.self_tune.tunes >= 1 && s.t > 3.5; }, 60000);
  engine->stop();
  ASSERT_TRUE(tuned);
  EXPECT_FALSE(engine->status().tuning_thread);
  TelemetrySample last;
  while (sub->pop(last)) {
  }
  // Every search ran on the tuning thread, through the two estimators.
  EXPECT_EQ(engine->status().tuning_searches,
            std::uint64_t(probe->searches.load() + cmp_probe->searches.load()));

  const EstimatorSelfTune st = engine->estimatorSelfTune(-1);
  EXPECT_TRUE(st.status.async);
  EXPECT_TRUE(st.status.enabled);
  // What the telemetry said last is the estimator's own count. Asynchronous: a result is
  // applied at its due sample or, when its search ran late, after it; never more than the
  // schedule has due, never without a search.
  EXPECT_EQ(last.self_tune.tunes, st.status.tunes);
  EXPECT_GE(st.status.tunes, 1u);
  EXPECT_LE(st.status.tunes, tunesBy(0.0, last.t));
  EXPECT_GE(std::uint32_t(probe->searches.load()), st.status.tunes);
  EXPECT_GT(st.status.last_tune_t, 2.9);
  // The search moved the jerk intensity away from its default.
  const double def = makeEstimator("ti-kf", model, kRate)->parameter("jerk_noise");
  EXPECT_NE(valueOf(st, "jerk_noise"), def);
  EXPECT_TRUE(probe->async.load());
  EXPECT_TRUE(cmp_probe->async.load());
  EXPECT_GE(cmp_probe->searches.load(), 1);
  const std::uint32_t cmp_tunes = engine->estimatorSelfTune(0).status.tunes;
  EXPECT_GE(cmp_tunes, 1u);
  EXPECT_LE(cmp_tunes, tunesBy(0.0, last.t));
  // No search ever ran on the worker (the thread that steps the estimators).
  for (const auto& p : {probe, cmp_probe}) {
    std::lock_guard lock(p->mutex);
    ASSERT_FALSE(p->search_threads.empty());
    for (const std::thread::id& id : p->search_threads)
      EXPECT_NE(id, p->step_thread);
  }
}

TEST_F(EngineSelfTune, FreeRunIsSynchronousAndEqualsAnOfflineRunSampleForSample) {
  constexpr std::uint64_t kCycles = 5000;  // 5 s: the first result is applied at 3 s
  auto probe = std::make_shared<Probe>();
  probe->capacity = kCycles;
  EngineOptions eo;
  eo.free_run = true;
  eo.max_cycles = kCycles;
  auto engine = makeEngine(recording("ti-kf", probe), eo);
  engine->start();
  EXPECT_FALSE(engine->status().tuning_thread);
  ASSERT_TRUE(engine->wait());
  const EstimatorSelfTune st = engine->estimatorSelfTune(-1);
  EXPECT_FALSE(st.status.async);
  EXPECT_FALSE(probe->async.load());
  EXPECT_EQ(st.status.tunes, tunesBy(0.0, double(kCycles - 1) / kRate));  // at 2.999 and 4.999 s
  EXPECT_EQ(st.status.tunes, 2u);
  EXPECT_EQ(st.status.late, 0u);
  EXPECT_EQ(engine->status().tuning_searches, 0u);

  ASSERT_TRUE(probe->has_reset);
  ASSERT_EQ(probe->inputs.size(), kCycles);
  auto offline = makeEstimator("ti-kf", model, kRate);
  offline->reset(probe->reset_q);
  EstimatorOutput out;
  std::size_t first_bad = kCycles;
  for (std::size_t k = 0; k < kCycles; ++k) {
    offline->step(probe->inputs[k], out);
    const EstimatorOutput& e = probe->outputs[k];
    if (first_bad == kCycles && (e.q != out.q || e.qd != out.qd || e.qdd != out.qdd)) {
      first_bad = k;
    }
  }
  EXPECT_EQ(first_bad, kCycles) << "first differing sample";
  EXPECT_EQ(offline->selfTuneStatus().tunes, st.status.tunes);
  EXPECT_EQ(offline->parameter("jerk_noise"), valueOf(st, "jerk_noise"));
}

TEST_F(EngineSelfTune, ForceOutputHoldsTheAdaptationUnlessAllowed) {
  // Stepped mode: the engine runs the posted searches on the caller after each cycle.
  auto engine = makeEngine(makeEstimator("ti-kf", model, kRate));
  ASSERT_TRUE(engine->setComparisonEstimator(0, makeEstimator("kf-pll", model, kRate)).posted());
  ASSERT_TRUE(engine->enableForce(true).posted());
  engine->runCycles(4000);
  ASSERT_TRUE(engine->status().force_enabled);
  EXPECT_FALSE(engine->status().adapt_with_force);
  for (int slot : {-1, 0}) {
    const EstimatorSelfTune st = engine->estimatorSelfTune(slot);
    EXPECT_TRUE(st.status.held) << slot;
    EXPECT_TRUE(st.status.enabled) << slot;  // `adapt` itself is untouched
    EXPECT_EQ(st.status.tunes, 0u) << slot;
  }
  EXPECT_EQ(engine->status().tuning_searches, 0u);

  ASSERT_TRUE(engine->setAdaptWithForce(true).posted());
  auto sub = engine->subscribe();
  const TelemetrySample last = runDrained(*engine, *sub, 4000);
  EXPECT_TRUE(engine->status().adapt_with_force);
  // Recording from t = 4 s (cycle 4000) to 7.999 s: windows close at 5.999 s (applied at
  // 6.999 s) and 7.999 s (searched, not yet due), for each of the two estimators.
  const std::uint32_t expected = tunesBy(4.0, 7.999);
  EXPECT_EQ(expected, 1u);
  for (int slot : {-1, 0}) {
    const EstimatorSelfTune st = engine->estimatorSelfTune(slot);
    EXPECT_FALSE(st.status.held) << slot;
    EXPECT_EQ(st.status.tunes, expected) << slot;
    EXPECT_NEAR(st.status.last_tune_t, 6.999, 1e-9) << slot;
  }
  EXPECT_EQ(engine->status().tuning_searches, 4u);
  EXPECT_TRUE(last.force_enabled);
  EXPECT_FALSE(last.self_tune.held);
  EXPECT_TRUE(last.self_tune.adapt_with_force);
  EXPECT_EQ(last.self_tune.tunes, expected);

  // Force off: adapting again without the setting; force on with it cleared: held again.
  ASSERT_TRUE(engine->setAdaptWithForce(false).posted());
  engine->runCycles(1);
  EXPECT_TRUE(engine->estimatorSelfTune(-1).status.held);
  ASSERT_TRUE(engine->enableForce(false).posted());
  engine->runCycles(1);
  EXPECT_FALSE(engine->estimatorSelfTune(-1).status.held);
}

TEST_F(EngineSelfTune, TheOptionLetsItAdaptWithForceFromTheStart) {
  EngineOptions eo;
  eo.adapt_with_force = true;
  auto engine = makeEngine(makeEstimator("ti-kf", model, kRate), eo);
  ASSERT_TRUE(engine->enableForce(true).posted());
  engine->runCycles(3200);
  EXPECT_TRUE(engine->status().adapt_with_force);
  const EstimatorSelfTune st = engine->estimatorSelfTune(-1);
  EXPECT_FALSE(st.status.held);
  EXPECT_EQ(st.status.tunes, tunesBy(0.0, 3.199));  // at 2.999 s
  EXPECT_EQ(st.status.tunes, 1u);
}

TEST_F(EngineSelfTune, SetParameterPinsAndReleaseGivesTheKeyBack) {
  auto engine = makeEngine(makeEstimator("ti-kf", model, kRate));
  auto sub = engine->subscribe();
  ASSERT_TRUE(engine->setEstimatorParameter(-1, "sigma_q", 2e-4).posted());
  engine->runCycles(1);
  EstimatorSelfTune st = engine->estimatorSelfTune(-1);
  EXPECT_TRUE(pinnedOf(st, "sigma_q"));
  EXPECT_FALSE(pinnedOf(st, "jerk_noise"));
  std::size_t sigma = 0;
  while (st.schema[sigma].key != "sigma_q")
    ++sigma;
  TelemetrySample s;
  ASSERT_TRUE(sub->pop(s));
  EXPECT_TRUE(s.self_tune.supported);
  EXPECT_EQ(s.self_tune.value_count, st.schema.size());
  EXPECT_EQ(s.self_tune.pinned_mask, 1u << sigma);
  EXPECT_FLOAT_EQ(s.self_tune.values[sigma], 2e-4f);

  // The search moves the free key and leaves the pinned one alone.
  const double jerk_before = valueOf(st, "jerk_noise");
  runDrained(*engine, *sub, 3200);
  st = engine->estimatorSelfTune(-1);
  EXPECT_EQ(st.status.tunes, tunesBy(0.0, 3.2));  // 3201 cycles: at 2.999 s
  EXPECT_EQ(st.status.tunes, 1u);
  EXPECT_EQ(valueOf(st, "sigma_q"), 2e-4);
  EXPECT_NE(valueOf(st, "jerk_noise"), jerk_before);

  ASSERT_TRUE(engine->releaseEstimatorParameter(-1, "sigma_q").posted());
  engine->runCycles(1);
  EXPECT_FALSE(pinnedOf(engine->estimatorSelfTune(-1), "sigma_q"));
  while (sub->pop(s)) {
  }
  EXPECT_EQ(s.self_tune.pinned_mask, 0u);

  ASSERT_TRUE(engine->setEstimatorParameter(-1, "sigma_q", 1e-4).posted());
  ASSERT_TRUE(engine->setEstimatorParameter(-1, "jerk_noise", 800.0).posted());
  ASSERT_TRUE(engine->releaseEstimatorParameter(-1, "").posted());  // all
  engine->runCycles(1);
  st = engine->estimatorSelfTune(-1);
  EXPECT_FALSE(pinnedOf(st, "sigma_q"));
  EXPECT_FALSE(pinnedOf(st, "jerk_noise"));

  const CommandTicket unknown = engine->releaseEstimatorParameter(-1, "nope");
  EXPECT_FALSE(unknown.posted());
  EXPECT_EQ(unknown.error,
            "estimator 'ti-kf' has no adaptive parameter 'nope' (adaptive: sigma_q, jerk_noise, "
            "bias_rw)");
  EXPECT_FALSE(engine->releaseEstimatorParameter(-1, "adapt").posted());
  EXPECT_EQ(engine->releaseEstimatorParameter(3, "sigma_q").error, "estimator slot 3 is empty");
}

TEST_F(EngineSelfTune, ReplacingAnEstimatorDuringItsSearchDefersItsDeletion) {
  auto probe = std::make_shared<Probe>();
  auto cmp_probe = std::make_shared<Probe>();
  probe->gate_open = false;
  // A failed assertion below must not leave the tuning thread at the gate (the engine's
  // destructor waits for it).
  struct OpenGate {
    Probe& p;
    ~OpenGate() { p.gate_open = true; }
  } open_gate{*probe};
  auto engine = makeEngine(recording("ti-kf", probe));
  engine->start();
  // The tuning thread polls the primary at once and waits at the gate, inside runPendingTune.
  ASSERT_TRUE(hapticon::test::waitFor([&] { return probe->in_search.load(); }))
      << "the tuning thread never polled the primary";
  ASSERT_TRUE(engine->setPrimaryEstimator(makeEstimator("ti-kf", model, kRate)).posted());
  ASSERT_TRUE(engine->setComparisonEstimator(0, recording("kf-pll", cmp_probe)).posted());
  // Wait until the worker has retired the old primary and the control side has collected it.
  const std::uint64_t seq = engine->setComparisonEstimator(1, nullptr).seq;
  ASSERT_NE(seq, 0u);
  ASSERT_TRUE(hapticon::test::waitFor([&] { return engine->commandResult(seq).has_value(); }))
      << "the worker never acknowledged the comparison change";
  (void)engine->status();  // collects the retired estimators
  EXPECT_FALSE(probe->destroyed.load()) << "deleted while its search was running";
  probe->gate_open = true;
  ASSERT_TRUE(hapticon::test::waitFor([&] { return probe->destroyed.load(); }))
      << "the old primary was never deleted";
  EXPECT_FALSE(probe->destroyed_during_search.load());

  // A comparison cleared while the tuning thread polls it, then the engine destroyed while it
  // may be inside a search: the engine stops the tuning thread before its estimators go.
  ASSERT_TRUE(hapticon::test::waitFor([&] { return cmp_probe->in_search.load(); }))
      << "the tuning thread never polled the comparison";
  ASSERT_TRUE(engine->setComparisonEstimator(0, nullptr).posted());
  (void)engine->status();
  auto last = std::make_shared<Probe>();
  ASSERT_TRUE(engine->setComparisonEstimator(2, recording("ti-kf", last)).posted());
  ASSERT_TRUE(hapticon::test::waitFor([&] { return last->in_search.load(); }))
      << "the tuning thread never polled the new comparison";
  engine.reset();
  EXPECT_TRUE(cmp_probe->destroyed.load());
  EXPECT_TRUE(last->destroyed.load());
  EXPECT_FALSE(cmp_probe->destroyed_during_search.load());
  EXPECT_FALSE(last->destroyed_during_search.load());
}

}  // namespace
}  // namespace hapticon::core
