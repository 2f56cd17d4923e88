// SPDX-License-Identifier: MIT
#pragma once
// TuningParameterBox: the Tuning tab's "Parameters" group (docs/console.md, "Tuning"). For the
// estimator chosen in "Tune", per parameter a slider (logarithmic where the parameter says so),
// a typed entry, its unit, its default and a reset-to-default button; changes reach the running
// filter through the session at once, without resetting it (only "Reset filter" and the
// parameters marked as resetting do). Undo / Redo step through the session's undo stack: a slider
// drag is one step, so is a typed value.
// Adaptive parameters (self-tuning) have a state button: "auto" while the self-tuning moves the
// value (the slider and the typed value follow the primary's telemetry, without pinning it),
// "pinned" once an explicit value holds it; clicking "pinned" releases the key, clicking "auto"
// pins the current value. The `adapt` switch itself is in TuningSelfTuneBox.
//
// Threads: GUI thread only.

#include <QGroupBox>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"

class QCheckBox;
class QComboBox;
class QGridLayout;
class QLineEdit;
class QPushButton;
class QSlider;
class QToolButton;

namespace hapticon::ui {

class TuningSession;

class TuningParameterBox : public QGroupBox {
  Q_OBJECT

 public:
  explicit TuningParameterBox(TuningSession& session, QWidget* parent = nullptr);

  // The slot whose parameters are shown (-1 primary).
  int tunedSlot() const { return tuned_slot_; }
  void setTunedSlot(int slot);
  // Refills "Tune" with the session's active slots (the tuned one, if still running, stays
  // chosen, else the primary) and enables the controls when `connected`; the rows are rebuilt
  // by rebuildRows().
  void rebuildSlots(bool connected);
  // One row per parameter of the tuned slot, set from the session.
  void rebuildRows();

  // The editors of a parameter of the tuned slot (nullptr if it has none).
  QSlider* slider(const std::string& key) const;
  QLineEdit* entry(const std::string& key) const;
  // Commits the entry's text as the operator pressing Enter does; returns the error shown, or
  // an empty string.
  QString commitEntry(const std::string& key);
  // The state button of an adaptive parameter (nullptr for other keys).
  QToolButton* pinButton(const std::string& key) const;

 signals:
  // A message for the tab's status line.
  void message(const QString& text, bool error);

 private:
  struct Row {
    core::ParameterInfo info;
    QSlider* slider = nullptr;
    QCheckBox* check = nullptr;
    QLineEdit* edit = nullptr;
    QPushButton* reset = nullptr;
    QToolButton* pin = nullptr;  // adaptive parameters only
  };

  void syncValues();
  // The adaptive rows only, from the session's live values: a slider being dragged and an entry
  // being typed in are left alone.
  void followLiveValues();
  void syncPin(Row& r);
  const Row* row(const std::string& key) const;

  TuningSession& session_;
  int tuned_slot_ = -1;
  bool updating_ = false;  // widgets being set from the session: no edits
  std::uint64_t drag_ = 0;

  QComboBox* tune_box_ = nullptr;
  QGridLayout* param_grid_ = nullptr;
  std::vector<Row> rows_;
  QPushButton* undo_button_ = nullptr;
  QPushButton* redo_button_ = nullptr;
  QPushButton* reset_filter_button_ = nullptr;
};

}  // namespace hapticon::ui
