// SPDX-License-Identifier: MIT
#pragma once
// TuningPanel: the console's estimator tuning tab (docs/console.md, "Tuning").
//   - Estimators: the primary (feeds the control law) and comparison estimators run side by
//     side, chosen from the factory's names; built here, posted through the engine's mailbox.
//   - Parameters of the estimator chosen in "Tune" (TuningParameterBox): per parameter a slider
//     (logarithmic where the parameter says so), a typed entry, its unit, its default and a
//     reset-to-default button; changes reach the running filter through the mailbox at once,
//     without resetting it (only "Reset filter" and the parameters marked as resetting do).
//     Undo / Redo (buttons, and the Edit menu with the standard shortcuts) step through the
//     tuning changes: a slider drag is one step, so are a typed value, a preset and an auto-tune
//     result.
//   - Self-tuning (TuningSelfTuneBox): the tuned estimator's `adapt` switch, Release all, the
//     engine's "adapt during force output" and the primary's self-tuning status; the adaptive
//     parameters' rows follow the live values and show whether each is adapting or pinned.
//   - Presets (TuningPresetBox): the built-in ones ("device-default", "paper") and JSON files
//     (load / save; the default folder is QStandardPaths::AppDataLocation/presets).
//   - Plots (TuningPlots) of q̂, q̂̇, q̂̈ of one joint for every running estimator over the truth
//     (dashed, in simulation), decimated to the pixel width by HistoryPlotFeed, over a rolling
//     window.
//   - Score table (TuningScoreTable), refreshed 4 times a second (less often when scoring gets
//     slow) over the plotted window: RMSE and lag against the truth when known, mean NIS with
//     its chi-square 95 % bounds (red outside) and innovation whiteness (share of
//     autocorrelation lags 1..20 outside +-1.96/sqrt N; red above 20 %).
//   - Auto-tune (TuningAutotuneBox) from the last N seconds of measured positions and torques
//     (core::autotune on a worker thread) with a progress bar and Cancel; the result is one
//     undoable change.
//
// Threads: GUI thread; the auto-tune runs on a QtConcurrent worker with its own copies of the
// device model and the samples, and reports back through a QFutureWatcher.

#include <QWidget>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/ui/plots/history_plot_feed.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QSlider;
class QTableWidget;
class QTimer;
class QToolButton;

namespace hapticon::ui {

class EngineController;
class MainWindow;
class TuningAutotuneBox;
class TuningParameterBox;
class TuningPlots;
class TuningPresetBox;
class TuningSelfTuneBox;

class TuningPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "tuning";

  explicit TuningPanel(EngineController& controller, QWidget* parent = nullptr);

  TuningSession& session() { return session_; }
  QUndoStack& undoStack() { return session_.undoStack(); }

  // The slot whose parameters the sliders show (-1 primary).
  int tunedSlot() const;
  void setTunedSlot(int slot);
  // The plotted and scored joint (0-based, 0..6).
  void setJoint(int joint);
  int joint() const;
  void setWindow(double seconds);
  double window() const;

  // The editors of a parameter of the tuned slot (nullptr if it has none).
  QSlider* slider(const std::string& key) const;
  QLineEdit* entry(const std::string& key) const;
  // Commits the entry's text as the operator pressing Enter does; returns the error shown, or
  // an empty string.
  QString commitEntry(const std::string& key);
  // Self-tuning: the state button of an adaptive parameter of the tuned slot (nullptr for other
  // keys), and the status line ("self-tuning: N tunes, last at t = X s, ...").
  QToolButton* pinButton(const std::string& key) const;
  QString selfTuneStatusText() const;

  // Presets: applies one (built-in or loaded) to every running estimator it names, as one undo
  // step. Returns an empty string or the error (also shown).
  QString applyPreset(const core::EstimatorPreset& preset);
  QString loadPresetFile(const QString& path);
  QString savePresetFile(const QString& path, const QString& name);
  static QString defaultPresetDirectory();

  // Auto-tune of the tuned slot's estimator from the last `seconds` of the history. Returns an
  // empty string when started, else the error (also shown). The budget overrides are for tests.
  QString startAutotune(double seconds);
  void cancelAutotune();
  bool autotuneRunning() const;
  void setAutotuneBudget(int grid_points, int max_refine_evaluations);
  // The last auto-tune's outcome ("" while none finished) and its error.
  QString lastAutotuneError() const;

  // Redraws the plots and, when `score`, the score table (timers call them while visible).
  void refresh(bool force = false);
  void refreshScores();
  QTableWidget* scoreTable() const;
  const HistoryPlotFeed& feed() const;
  // The last message shown under the controls.
  QString statusText() const;
  // The divergence guard's count for the tuned slot, "restarts: N (last: reason)" ("restarts: 0"
  // before any), from the latest telemetry; restartsText(e) formats one estimate's.
  QString restartsText() const;
  static QString restartsText(const core::EstimateTelemetry& estimate);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  QWidget* buildEstimatorBox();
  void rebuildEstimatorChoice();
  void showMessage(const QString& text, bool error);

  EngineController& controller_;
  TuningSession session_;
  bool updating_ = false;  // widgets being set from the session: no edits

  QComboBox* primary_box_ = nullptr;
  QWidget* compare_box_ = nullptr;
  std::vector<QCheckBox*> compare_checks_;
  TuningParameterBox* parameters_ = nullptr;
  TuningPresetBox* presets_ = nullptr;
  TuningSelfTuneBox* self_tune_ = nullptr;
  TuningAutotuneBox* autotune_ = nullptr;
  TuningPlots* plots_ = nullptr;
  QLabel* status_label_ = nullptr;
  QLabel* restarts_label_ = nullptr;
  QTimer* score_timer_ = nullptr;
};

// Adds the Tuning tab to the window, and an Edit menu (before View) with the tab's Undo and
// Redo (standard shortcuts). Returns the panel.
TuningPanel* addTuningPanel(MainWindow& window, EngineController& controller);

}  // namespace hapticon::ui
