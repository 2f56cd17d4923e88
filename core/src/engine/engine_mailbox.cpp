// SPDX-License-Identifier: MIT
// The engine's mailbox: commands posted on a control thread (validated there, then pushed on
// the lock-free command ring), applied on the worker before the next cycle, and acknowledged
// back; the fault and ack logs collected on the control side. The estimator commands are
// posted from engine_estimators.cpp.
#include <algorithm>
#include <array>
#include <exception>
#include <string>

#include "engine/engine_detail.hpp"
#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core {

std::string_view toString(CommandType t) {
  switch (t) {
    case CommandType::EnableForce:
      return "enable_force";
    case CommandType::DisableForce:
      return "disable_force";
    case CommandType::EmergencyStop:
      return "emergency_stop";
    case CommandType::ResetFault:
      return "reset_fault";
    case CommandType::EnableDrives:
      return "enable_drives";
    case CommandType::DisableDrives:
      return "disable_drives";
    case CommandType::SetEstimatorParameter:
      return "set_estimator_parameter";
    case CommandType::SetPrimaryEstimator:
      return "set_primary_estimator";
    case CommandType::SetComparisonEstimator:
      return "set_comparison_estimator";
    case CommandType::SetControlParams:
      return "set_control_params";
    case CommandType::SetSafetyLimits:
      return "set_safety_limits";
    case CommandType::StartProgram:
      return "start_program";
    case CommandType::AbortProgram:
      return "abort_program";
    case CommandType::ReleaseEstimatorParameter:
      return "release_estimator_parameter";
    case CommandType::SetAdaptWithForce:
      return "set_adapt_with_force";
  }
  return "unknown";
}

namespace {

constexpr int kMaxCommandsPerCycle = 16;

void copyText(std::array<char, 128>& dst, const char* src) {
  std::size_t n = 0;
  while (src[n] != '\0' && n + 1 < dst.size()) {
    dst[n] = src[n];
    ++n;
  }
  dst[n] = '\0';
}

}  // namespace

namespace detail {

CommandTicket refused(std::string why) {
  CommandTicket t;
  t.error = std::move(why);
  return t;
}

}  // namespace detail

using detail::refused;

// ---------------------------------------------------------------------------------------------
// Mailbox, worker side.

void Engine::ack(const Command& cmd, bool ok, const char* message, const FaultInfo& cause) {
  CommandAck a;
  a.seq = cmd.seq;
  a.type = cmd.type;
  a.ok = ok;
  a.cycle = cycle_;
  copyText(a.message, message);
  a.cause = cause;
  acks_.tryPush(a);
  last_applied_.store(cmd.seq, std::memory_order_release);
  commands_applied_.store(commands_applied_.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
}

void Engine::retire(Estimator* e) {
  if (e != nullptr && !retired_.tryPush(e)) {
    // Cannot happen with the control side's bookkeeping (see post()); never leak silently.
    std::terminate();
  }
}

void Engine::applyCommands() {
  Command cmd;
  for (int i = 0; i < kMaxCommandsPerCycle && commands_.tryPop(cmd); ++i)
    applyCommand(cmd);
}

void Engine::applyCommand(Command& cmd) {
  const DeviceState state = device_.state();
  switch (cmd.type) {
    case CommandType::EnableForce:
      if (state != DeviceState::Enabled) {
        ack(cmd, false,
            state == DeviceState::Fault ? "refused: device in fault (reset it first)"
                                        : "refused: drives are not enabled");
        return;
      }
      force_enabled_ = true;
      ack(cmd, true, "ok");
      return;
    case CommandType::DisableForce:
      force_enabled_ = false;
      if (program_ != nullptr) endProgram("force output was disabled");
      ack(cmd, true, "ok");
      return;
    case CommandType::EmergencyStop:
      force_enabled_ = false;
      if (program_ != nullptr) endProgram("emergency stop");
      if (state == DeviceState::Enabled) {
        estop_pending_ = true;
        ack(cmd, true, "ok: emergency stop, torques zero from this cycle");
      } else {
        ack(cmd, true, "ok: drives already not producing torque");
      }
      return;
    case CommandType::ResetFault:
      if (state != DeviceState::Fault) {
        ack(cmd, false, "refused: device is not in fault");
        return;
      }
      if (violation_.tripped()) {
        ack(cmd, false, "refused: the cause persists", violation_);
        return;
      }
      if (const IoResult r = device_.reset(); !r.ok()) {
        ack(cmd, false, r.reason);  // the backend refuses: its cause persists
        return;
      }
      active_fault_ = {};
      fault_code_.store(FaultCode::None, std::memory_order_release);
      force_enabled_ = false;
      ack(cmd, true, "ok: fault cleared, force output off until enabled");
      return;
    case CommandType::EnableDrives: {
      if (state == DeviceState::Enabled) {
        ack(cmd, true, "ok: already enabled");
        return;
      }
      const IoResult r = device_.enable();
      ack(cmd, r.ok(), r.ok() ? "ok" : device_.lastError());
      return;
    }
    case CommandType::DisableDrives: {
      force_enabled_ = false;
      if (state == DeviceState::Configured) {
        ack(cmd, true, "ok: already disabled");
        return;
      }
      const IoResult r = device_.disable();
      if (state == DeviceState::Fault) {
        active_fault_ = {};
        fault_code_.store(FaultCode::None, std::memory_order_release);
      }
      ack(cmd, r.ok(), r.ok() ? "ok" : r.reason);
      return;
    }
    case CommandType::SetEstimatorParameter: {
      Estimator* e = slotEstimator(cmd.slot);
      if (e == nullptr) {
        ack(cmd, false, "refused: estimator slot is empty");
        return;
      }
      try {
        e->setParameter(std::string_view(cmd.key.data()), cmd.value);
        if (cmd.slot < 0) self_tune_dirty_ = true;
        ack(cmd, true, "ok");
      } catch (const std::exception& ex) {
        ack(cmd, false, ex.what());
      }
      return;
    }
    case CommandType::SetPrimaryEstimator: {
      Estimator* incoming = cmd.estimator;
      cmd.estimator = nullptr;
      if (estimators_started_ && have_q_) incoming->reset(last_q_);
      retire(primary_.release());
      primary_.reset(incoming);
      primary_out_ = EstimatorOutput{};
      self_tune_dirty_ = true;
      epoch_ = cmd.seq;
      ack(cmd, true, "ok");
      return;
    }
    case CommandType::SetComparisonEstimator: {
      Estimator* incoming = cmd.estimator;
      cmd.estimator = nullptr;
      auto& slot = comparison_[static_cast<std::size_t>(cmd.slot)];
      if (incoming != nullptr && estimators_started_ && have_q_) incoming->reset(last_q_);
      retire(slot.release());
      slot.reset(incoming);
      comparison_out_[static_cast<std::size_t>(cmd.slot)] = EstimatorOutput{};
      epoch_ = cmd.seq;
      ack(cmd, true, "ok");
      return;
    }
    case CommandType::SetControlParams:
      control_params_ = cmd.control;
      environment_changed_ = true;
      ack(cmd, true, "ok");
      return;
    case CommandType::SetSafetyLimits:
      safety_.setLimits(cmd.safety);
      miss_tolerance_.store(safety_.missingTrip() - 1, std::memory_order_relaxed);
      ack(cmd, true, "ok");
      return;
    case CommandType::StartProgram: {
      TorqueProgram* incoming = cmd.program;
      cmd.program = nullptr;
      const char* why = nullptr;
      if (program_ != nullptr) {
        why = "refused: a program is already running";
      } else if (state != DeviceState::Enabled || !force_enabled_) {
        why = "refused: force output is off (enable force first)";
      }
      if (why != nullptr) {
        incoming->abort(why);
        if (!programs_done_.tryPush(incoming)) std::terminate();  // one in flight at a time
        ack(cmd, false, why);
        return;
      }
      program_ = incoming;
      ack(cmd, true, "ok");
      return;
    }
    case CommandType::ReleaseEstimatorParameter: {
      Estimator* e = slotEstimator(cmd.slot);
      if (e == nullptr) {
        ack(cmd, false, "refused: estimator slot is empty");
        return;
      }
      try {
        const std::string_view key(cmd.key.data());
        if (key.empty()) {
          e->releaseAll();
        } else {
          e->releaseParameter(key);
        }
        if (cmd.slot < 0) self_tune_dirty_ = true;
        ack(cmd, true, "ok: released to the self-tuning");
      } catch (const std::exception& ex) {
        ack(cmd, false, ex.what());
      }
      return;
    }
    case CommandType::SetAdaptWithForce:
      adapt_with_force_ = cmd.value != 0.0;
      adapt_with_force_flag_.store(adapt_with_force_, std::memory_order_relaxed);
      ack(cmd, true, "ok");
      return;
    case CommandType::AbortProgram:
      if (program_ == nullptr) {
        ack(cmd, false, "refused: no program is running");
        return;
      }
      endProgram("aborted by the operator");
      ack(cmd, true, "ok: program aborted, torque back to the control law");
      return;
  }
}

void Engine::endProgram(const char* abort_reason) {
  if (abort_reason != nullptr) program_->abort(abort_reason);
  if (!programs_done_.tryPush(program_)) std::terminate();  // control side never lets it fill
  program_ = nullptr;
}

// ---------------------------------------------------------------------------------------------
// Control side.

void Engine::collectLocked() {
  CommandAck a;
  while (acks_.tryPop(a)) {
    if (ack_log_.size() == detail::kAckLogSize) ack_log_.erase(ack_log_.begin());
    ack_log_.push_back(a);
  }
  FaultInfo f;
  while (fault_ring_.tryPop(f))
    fault_log_.push_back(f);
  Estimator* e = nullptr;
  while (retired_.tryPop(e))
    disposeEstimator(e);  // never while the tuning thread runs its search (engine_tuning.cpp)
}

CommandTicket Engine::post(Command& cmd) {
  // Called with control_mutex_ held. Retired estimators are collected before every post, so
  // at most the commands in flight (<= CommandRing capacity) can retire one estimator each
  // before the next collection: the RetireRing (256) never fills.
  collectLocked();
  cmd.seq = next_seq_;
  if (!commands_.tryPush(cmd)) {
    CommandTicket t;
    t.error = "the engine's mailbox is full (the worker is not running or is stalled)";
    return t;
  }
  ++next_seq_;
  CommandTicket t;
  t.seq = cmd.seq;
  return t;
}

CommandTicket Engine::enableForce(bool on) {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = on ? CommandType::EnableForce : CommandType::DisableForce;
  if (on) {
    if (const char* why = device_.backend().forceRefusal()) {
      CommandTicket t;
      t.error = std::string("refused: ") + why;
      return t;
    }
  }
  return post(c);
}

CommandTicket Engine::emergencyStop() {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::EmergencyStop;
  return post(c);
}

CommandTicket Engine::resetFault() {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::ResetFault;
  return post(c);
}

CommandTicket Engine::enableDrives(bool on) {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = on ? CommandType::EnableDrives : CommandType::DisableDrives;
  return post(c);
}

CommandTicket Engine::setControlParams(const ControlParams& params) {
  if (const char* why = validate(params)) return refused(std::string("control parameters: ") + why);
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::SetControlParams;
  c.control = params;
  return post(c);
}

CommandTicket Engine::setSafetyLimits(const SafetyLimits& limits) {
  if (const char* why = validate(limits)) return refused(std::string("safety limits: ") + why);
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::SetSafetyLimits;
  c.safety = limits;
  return post(c);
}

CommandTicket Engine::startProgram(std::unique_ptr<TorqueProgram> program) {
  if (!program) return refused("startProgram: no program");
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::StartProgram;
  c.program = program.get();
  CommandTicket t = post(c);
  if (t.posted()) program.release();  // the worker owns it now
  return t;
}

CommandTicket Engine::abortProgram() {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::AbortProgram;
  return post(c);
}

std::unique_ptr<TorqueProgram> Engine::takeFinishedProgram() {
  std::lock_guard lock(control_mutex_);
  TorqueProgram* p = nullptr;
  if (!programs_done_.tryPop(p)) return nullptr;
  return std::unique_ptr<TorqueProgram>(p);
}

std::optional<CommandAck> Engine::commandResult(std::uint64_t seq) {
  std::lock_guard lock(control_mutex_);
  collectLocked();
  for (auto it = ack_log_.rbegin(); it != ack_log_.rend(); ++it) {
    if (it->seq == seq) return *it;
  }
  return std::nullopt;
}

std::vector<FaultInfo> Engine::faults() {
  std::lock_guard lock(control_mutex_);
  collectLocked();
  return fault_log_;
}

}  // namespace hapticon::core
