// SPDX-License-Identifier: MIT
// The engine's self-tuning off the worker (docs/architecture.md, "Threads"): the registry of
// the estimators it runs, the tuning thread that runs their pending searches, the stepped
// mode's inline searches, the slots' self-tuning read-out and the two commands (release a pinned
// parameter, adapt during force output). The worker's side (hold while force output is on, the
// telemetry) is at the end.
//
// Lifetime: an estimator is registered by the control thread that hands it to the worker, after
// the command is posted, and leaves the registry when it comes back retired (collectLocked), so
// the tuning thread only ever sees estimators that exist. The tuning thread marks the one whose
// search it runs (tune_busy_) and releases tune_mutex_ for the search; a control thread that
// retires that estimator meanwhile hands it to the graveyard instead of deleting it, and the
// tuning thread deletes it once its search returns. Nobody waits for a search but stop().
#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "engine/engine_detail.hpp"
#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core {

using detail::refused;

namespace {

constexpr auto kTunePoll = std::chrono::milliseconds(2);  // idle poll of the tuning thread

}  // namespace

// ---------------------------------------------------------------------------------------------
// Registry, control side.

void Engine::prepareTuning(Estimator& e) const {
  if (async_tuning_) e.setAsyncTuning(true);
}

void Engine::registerTuning(Estimator* e) {
  std::lock_guard lock(tune_mutex_);
  tune_list_.push_back(e);
}

void Engine::disposeEstimator(Estimator* e) {
  {
    std::lock_guard lock(tune_mutex_);
    tune_list_.erase(std::remove(tune_list_.begin(), tune_list_.end(), e), tune_list_.end());
    if (tune_busy_ == e) {
      tune_graveyard_.push_back(e);
      return;
    }
  }
  delete e;
}

// ---------------------------------------------------------------------------------------------
// Tuning thread.

void Engine::startTuning() {
  if (!async_tuning_ || tuner_.joinable()) return;
  {
    std::lock_guard lock(tune_mutex_);
    tune_stop_ = false;
  }
  tuner_ = std::thread([this] { tuningMain(); });
}

void Engine::stopTuning() {
  if (!tuner_.joinable()) return;
  {
    std::lock_guard lock(tune_mutex_);
    tune_stop_ = true;
  }
  tune_cv_.notify_all();
  tuner_.join();  // waits for a search in progress (at most a few tenths of a second)
}

void Engine::tuningMain() {
  std::unique_lock lock(tune_mutex_);
  std::size_t next = 0;
  std::size_t idle = 0;  // estimators polled in a row without a search
  while (!tune_stop_) {
    if (tune_list_.empty() || idle >= tune_list_.size()) {
      idle = 0;
      tune_cv_.wait_for(lock, kTunePoll, [this] { return tune_stop_; });
      continue;
    }
    if (next >= tune_list_.size()) next = 0;
    Estimator* e = tune_list_[next++];
    tune_busy_ = e;
    lock.unlock();
    const bool ran = e->runPendingTune();
    lock.lock();
    tune_busy_ = nullptr;
    const auto dead = std::find(tune_graveyard_.begin(), tune_graveyard_.end(), e);
    if (dead != tune_graveyard_.end()) {
      tune_graveyard_.erase(dead);
      lock.unlock();
      delete e;  // retired by the control side during its search
      lock.lock();
    }
    if (ran) {
      tune_searches_.fetch_add(1, std::memory_order_relaxed);
      idle = 0;
    } else {
      ++idle;
    }
  }
}

void Engine::runPendingTunesInline() {
  if (!async_tuning_) return;
  std::lock_guard lock(tune_mutex_);
  for (Estimator* e : tune_list_) {
    if (e->runPendingTune()) tune_searches_.fetch_add(1, std::memory_order_relaxed);
  }
}

// ---------------------------------------------------------------------------------------------
// Commands and read-out, control side.

CommandTicket Engine::releaseEstimatorParameter(int slot, std::string_view key) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) {
    return refused("estimator slot " + std::to_string(slot) + " out of range (expected -1 to " +
                   std::to_string(kMaxComparisonEstimators - 1) + ")");
  }
  const Estimator* e = shadowLocked(slot);
  if (e == nullptr) return refused("estimator slot " + std::to_string(slot) + " is empty");
  const int index = key.empty() ? -1 : e->parameterIndex(key);
  if (!key.empty() && (index < 0 || !e->parameters()[static_cast<std::size_t>(index)].adaptive)) {
    std::string adaptive;
    for (const ParameterInfo& p : e->parameters()) {
      if (p.adaptive) adaptive += (adaptive.empty() ? "" : ", ") + p.key;
    }
    return refused("estimator '" + std::string(e->name()) + "' has no adaptive parameter '" +
                   std::string(key) +
                   "' (adaptive: " + (adaptive.empty() ? std::string("none") : adaptive) + ")");
  }
  // The worker applies it by index on this very estimator (Engine::applyParameterCommand).
  Command c;
  c.type = CommandType::ReleaseEstimatorParameter;
  c.slot = slot;
  c.param = index;  // -1: every adaptive parameter
  c.target = e;
  return post(c);
}

CommandTicket Engine::setAdaptWithForce(bool allow) {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::SetAdaptWithForce;
  c.value = allow ? 1.0 : 0.0;
  return post(c);
}

EstimatorSelfTune Engine::estimatorSelfTune(int slot) {
  if (running()) throw std::logic_error("estimatorSelfTune: the engine is running (stop it first)");
  EstimatorSelfTune out;
  if (slot < -1 || slot >= kMaxComparisonEstimators) return out;
  const Estimator* e = slotEstimator(slot);
  if (e == nullptr) return out;
  out.estimator = std::string(e->name());
  out.status = e->selfTuneStatus();
  out.schema = e->parameters();
  for (const ParameterInfo& p : out.schema) {
    out.values.push_back(e->parameter(p.key));
    out.pinned.push_back(e->pinned(p.key));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Worker side: real-time safe (virtual calls, no allocation).

void Engine::holdAdaptation() {
  const bool hold = force_enabled_ && !adapt_with_force_;
  primary_->holdAdaptation(hold);
  for (auto& e : comparison_) {
    if (e) e->holdAdaptation(hold);
  }
}

void Engine::fillSelfTune(SelfTuneTelemetry& t) {
  const SelfTuneStatus st = primary_->selfTuneStatus();
  if (self_tune_dirty_ || st.tunes != t.tunes) {
    const std::vector<ParameterInfo>& schema = primary_->parameters();
    const std::size_t n = std::min(schema.size(), kSelfTuneTelemetryValues);
    std::uint32_t mask = 0;
    for (std::size_t i = 0; i < n; ++i) {
      t.values[i] = static_cast<float>(primary_->parameterAt(i));
      if (primary_->pinnedAt(i)) mask |= 1u << i;
    }
    t.value_count = static_cast<std::uint8_t>(n);
    t.pinned_mask = mask;
    self_tune_dirty_ = false;
  }
  t.supported = st.supported;
  t.enabled = st.enabled;
  t.held = st.held;
  t.async = st.async;
  t.adapt_with_force = adapt_with_force_;
  t.tunes = st.tunes;
  t.late = st.late;
  t.skipped = st.skipped;
  t.last_tune_t = st.last_tune_t;
}

}  // namespace hapticon::core
