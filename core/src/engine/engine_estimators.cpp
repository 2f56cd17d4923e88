// SPDX-License-Identifier: MIT
// The engine's estimator slots, control side: a parameter change validated against the
// schema, a new primary or comparison estimator handed to the worker, and the shadow tables
// (names by epoch, schema and values by slot) that answer for the slots without touching the
// worker's estimators. The worker applies these commands in engine_mailbox.cpp.
#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "engine/engine_detail.hpp"
#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core {

namespace {

constexpr std::size_t kTableLogSize = 32;

}  // namespace

namespace detail {

std::vector<double> parameterValues(const Estimator& e) {
  std::vector<double> v;
  v.reserve(e.parameters().size());
  for (const ParameterInfo& p : e.parameters())
    v.push_back(e.parameter(p.key));
  return v;
}

}  // namespace detail

using detail::parameterValues;
using detail::refused;

const Estimator* Engine::shadowLocked(int slot) const {
  return shadow_[static_cast<std::size_t>(slot + 1)];
}

CommandTicket Engine::setEstimatorParameter(int slot, std::string_view key, double value) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) {
    return refused("estimator slot " + std::to_string(slot) + " out of range (expected -1 to " +
                   std::to_string(kMaxComparisonEstimators - 1) + ")");
  }
  const Estimator* e = shadowLocked(slot);
  if (e == nullptr) return refused("estimator slot " + std::to_string(slot) + " is empty");
  const int index = e->parameterIndex(key);
  if (index < 0) {
    std::string known;
    for (const ParameterInfo& p : e->parameters())
      known += (known.empty() ? "" : ", ") + p.key;
    return refused("estimator '" + std::string(e->name()) + "' has no parameter '" +
                   std::string(key) + "' (known: " + known + ")");
  }
  const auto i = static_cast<std::size_t>(index);
  if (e->parameterRefusal(i, value) != nullptr) {
    const ParameterInfo& info = e->parameters()[i];
    return refused("estimator '" + std::string(e->name()) + "' parameter '" + info.key +
                   "' = " + std::to_string(value) + " " + info.unit + " out of range (expected " +
                   std::to_string(info.min_value) + " to " + std::to_string(info.max_value) + ")");
  }
  // The worker applies it by index on this very estimator (Engine::applyParameterCommand).
  Command c;
  c.type = CommandType::SetEstimatorParameter;
  c.slot = slot;
  c.param = index;
  c.target = e;
  c.value = value;
  CommandTicket t = post(c);
  if (t.posted()) {
    auto& values = shadow_values_[static_cast<std::size_t>(slot + 1)];
    if (i < values.size()) values[i] = value;
  }
  return t;
}

CommandTicket Engine::setPrimaryEstimator(std::unique_ptr<Estimator> estimator) {
  std::lock_guard lock(control_mutex_);
  if (!estimator) return refused("setPrimaryEstimator: expected an estimator, got null");
  Command c;
  c.type = CommandType::SetPrimaryEstimator;
  c.estimator = estimator.get();
  std::vector<double> values = parameterValues(*estimator);  // before the worker owns it
  prepareTuning(*estimator);
  CommandTicket t = post(c);
  if (!t.posted()) return t;
  registerTuning(estimator.get());
  EstimatorTable table = tables_.back();
  table.primary = std::string(estimator->name());
  table.epoch = t.seq;
  shadow_values_[0] = std::move(values);
  shadow_[0] = estimator.release();
  if (tables_.size() == kTableLogSize) tables_.erase(tables_.begin());
  tables_.push_back(std::move(table));
  return t;
}

CommandTicket Engine::setComparisonEstimator(int slot, std::unique_ptr<Estimator> estimator) {
  std::lock_guard lock(control_mutex_);
  if (slot < 0 || slot >= kMaxComparisonEstimators) {
    return refused("comparison slot " + std::to_string(slot) + " out of range (expected 0 to " +
                   std::to_string(kMaxComparisonEstimators - 1) + ")");
  }
  Command c;
  c.type = CommandType::SetComparisonEstimator;
  c.slot = slot;
  c.estimator = estimator.get();
  std::vector<double> values = estimator ? parameterValues(*estimator) : std::vector<double>{};
  if (estimator) prepareTuning(*estimator);
  CommandTicket t = post(c);
  if (!t.posted()) return t;
  if (estimator) registerTuning(estimator.get());
  EstimatorTable table = tables_.back();
  table.comparison[static_cast<std::size_t>(slot)] =
      estimator ? std::string(estimator->name()) : std::string();
  table.epoch = t.seq;
  shadow_values_[static_cast<std::size_t>(slot + 1)] = std::move(values);
  shadow_[static_cast<std::size_t>(slot + 1)] = estimator.release();
  if (tables_.size() == kTableLogSize) tables_.erase(tables_.begin());
  tables_.push_back(std::move(table));
  return t;
}

EstimatorTable Engine::estimatorTable(std::uint64_t epoch) {
  std::lock_guard lock(control_mutex_);
  for (auto it = tables_.rbegin(); it != tables_.rend(); ++it) {
    if (it->epoch == epoch) return *it;
  }
  return tables_.back();
}

EstimatorTable Engine::estimatorTable() {
  std::lock_guard lock(control_mutex_);
  return tables_.back();
}

std::vector<ParameterInfo> Engine::estimatorParameters(int slot) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) return {};
  const Estimator* e = shadowLocked(slot);
  return e != nullptr ? e->parameters() : std::vector<ParameterInfo>{};
}

std::vector<double> Engine::estimatorParameterValues(int slot) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) return {};
  if (shadowLocked(slot) == nullptr) return {};
  return shadow_values_[static_cast<std::size_t>(slot + 1)];
}

}  // namespace hapticon::core
