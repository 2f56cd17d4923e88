// SPDX-License-Identifier: MIT
#pragma once
// TuningSession: the Tuning panel's link to the running estimators. It mirrors, per estimator
// slot (-1 primary, 0..kMaxComparisonEstimators-1 comparison), the estimator's name, its
// parameter schema and current values (read back from core::Engine), posts every change through
// the engine's lock-free mailbox (setEstimatorParameter; estimators built here, off the
// real-time thread, for setPrimaryEstimator / setComparisonEstimator), and keeps the undo stack
// of tuning changes: a slider drag is one step (commands of one drag merge), a typed value, a
// preset load and an auto-tune result one step each. Changing an estimator or reconnecting is
// not a tuning step; an undo step whose estimator has since been replaced is skipped with a
// message.
//
// It never subscribes to the engine's telemetry, and drops its view of the engine on
// EngineController::engineChanged() (the new engine is read afresh; the undo stack is cleared).
// Acknowledgements of its own commands are polled on telemetryUpdated(); a refused one is
// reported through message().
//
// Self-tuning (docs/estimators.md, "Self-tuning"): an explicit value of an adaptive parameter
// (slider, typed value, preset, auto-tune, undo) pins it in the engine; releaseParameter() gives
// it back. The primary's adaptive values and pins follow the telemetry (the engine's
// SelfTuneTelemetry) without any command, so following them never pins anything; the live
// values are taken only from samples after the session's own commands were applied. The
// comparison slots' pins are mirrored from the session's own commands.
//
// Threads: GUI thread only.

#include <QObject>
#include <QString>
#include <QUndoStack>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::ui {

class EngineController;

struct TuningChange {
  int slot = -1;          // -1 primary, 0.. comparison
  std::string estimator;  // the estimator the change was made for
  std::string key;
  double before = 0.0;
  double after = 0.0;
};

class TuningSession : public QObject {
  Q_OBJECT

 public:
  struct Slot {
    std::string estimator;  // empty: unused
    std::vector<core::ParameterInfo> schema;
    std::vector<double> values;  // same order as schema
    std::vector<char> pinned;    // same order: an adaptive key pinned by an explicit value
  };

  explicit TuningSession(EngineController& controller, QObject* parent = nullptr);
  ~TuningSession() override;

  EngineController& controller() const { return controller_; }
  bool connected() const;
  // The slot (-1 primary) or nullptr when unused or not connected.
  const Slot* slot(int s) const;
  // Used slots, primary first.
  std::vector<int> activeSlots() const;
  // The comparison slot running `name`, or -2 if none does.
  int comparisonSlotOf(const std::string& name) const;
  // Current value of a slot's parameter (NaN if unknown).
  double value(int slot, const std::string& key) const;
  const core::ParameterInfo* info(int slot, const std::string& key) const;
  // Whether an adaptive parameter of a slot is pinned (false for other keys).
  bool pinned(int slot, const std::string& key) const;
  // The primary's self-tuning as of the newest telemetry sample of the current primary
  // (supported = false until one arrived).
  const core::SelfTuneTelemetry& primarySelfTune() const { return self_tune_; }

  QUndoStack& undoStack() { return undo_; }

  // A new value for one parameter, as one undo step; changes with the same non-zero `drag`
  // that follow each other merge into one step (a slider drag). Returns an empty string, or
  // why it was refused (nothing changes then).
  QString setParameter(int slot, const std::string& key, double value, std::uint64_t drag = 0);
  // Several values at once (a preset, an auto-tune result) as one undo step titled `text`.
  // Values equal to the current ones are left out; returns the error of the first refused one
  // (nothing is pushed then).
  QString setValues(const QString& text, std::vector<TuningChange> changes);
  // Applies changes without the undo stack (undo/redo use it): `forward` sets `after`, else
  // `before`. Changes for a slot now running another estimator are skipped.
  void apply(const std::vector<TuningChange>& changes, bool forward);

  // Replaces the primary estimator by a new `name` with its default values. Returns an empty
  // string or the reason.
  QString setPrimaryEstimator(const std::string& name);
  // Starts `name` in a free comparison slot, or stops the slot running it (on = false).
  QString setComparison(const std::string& name, bool on);
  // Restarts a slot's filter: a new estimator of the same name with the slot's current values.
  QString resetFilter(int slot);
  // Gives a pinned adaptive parameter back to the self-tuning; an empty key releases all of the
  // slot's. Not an undo step.
  QString releaseParameter(int slot, const std::string& key);
  // Pins an adaptive parameter at the value in force (posts it explicitly; not an undo step).
  QString pinParameter(int slot, const std::string& key);
  // The engine's "adapt during force output" setting (not an undo step).
  QString setAdaptWithForce(bool allow);

  // A fresh drag id for setParameter().
  std::uint64_t newDrag() { return ++drag_counter_; }
  // Reads the engine's estimator table, schemas and values again.
  void reload();
  // Polls the acks of posted commands (telemetryUpdated() calls it).
  void pollAcks();

 signals:
  // The estimators in use changed (or the engine did): schemas and values were read again.
  void slotsChanged();
  // A slot's values changed (slider, typed entry, undo, preset, auto-tune).
  void valuesChanged(int slot);
  // A message for the operator; error: show it as one.
  void message(const QString& text, bool error);
  // The primary's adaptive values or pins moved with the telemetry (not an operator change).
  void liveValuesChanged(int slot);
  // A new primary self-tuning sample was read (status line).
  void selfTuneUpdated();

 private:
  Slot* mutableSlot(int s);
  QString post(int slot, const std::string& key, double value);
  void followTelemetry();
  std::unique_ptr<core::Estimator> build(const std::string& name, const Slot* values_from,
                                         QString& error) const;

  EngineController& controller_;
  std::vector<Slot> slots_;  // [slot + 1]
  QUndoStack undo_;
  struct Pending {
    std::uint64_t seq;
    QString what;
  };
  std::vector<Pending> pending_;
  std::uint64_t drag_counter_ = 0;
  bool applying_ = false;  // setParameter has posted the value its command's first redo() sets
  std::uint64_t primary_epoch_ = 0;  // estimator table epoch of the primary read by reload()
  std::uint64_t acked_cycle_ = 0;    // cycle before which the newest acked command was applied
  core::SelfTuneTelemetry self_tune_;
};

}  // namespace hapticon::ui
