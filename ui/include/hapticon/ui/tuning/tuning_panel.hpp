// SPDX-License-Identifier: MIT
#pragma once
// TuningPanel: the console's estimator tuning tab (docs/console.md, "Tuning").
//   - Estimators: the primary (feeds the control law) and comparison estimators run side by
//     side, chosen from the factory's names; built here, posted through the engine's mailbox.
//   - Parameters of the estimator chosen in "Tune": per parameter a slider (logarithmic where
//     the parameter says so), a typed entry, its unit, its default and a reset-to-default button;
//     changes reach the running filter through the mailbox at once, without resetting it (only
//     "Reset filter" and the parameters marked as resetting do). Undo / Redo (buttons, and the
//     Edit menu with the standard shortcuts) step through the tuning changes: a slider drag is
//     one step, so are a typed value, a preset and an auto-tune result.
//   - Presets: the built-in ones ("device-default", "paper") and JSON files (load / save; the
//     default folder is QStandardPaths::AppDataLocation/presets).
//   - Plots of q̂, q̂̇, q̂̈ of one joint for every running estimator over the truth (dashed, in
//     simulation), decimated to the pixel width by HistoryPlotFeed, over a rolling window.
//   - Score table, refreshed 4 times a second (less often when scoring gets slow) over the plotted
//   window: RMSE and lag against the
//     truth when known, mean NIS with its chi-square 95 % bounds (red outside) and innovation
//     whiteness (share of autocorrelation lags 1..20 outside +-1.96/sqrt N; red above 20 %).
//   - Auto-tune from the last N seconds of measured positions and torques (core::autotune on a
//     worker thread) with a progress bar and Cancel; the result is one undoable change.
//
// Threads: GUI thread; the auto-tune runs on a QtConcurrent worker with its own copies of the
// device model and the samples, and reports back through a QFutureWatcher.

#include <QFutureWatcher>
#include <QWidget>
#include <array>
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/ui/plots/history_plot_feed.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"

class QCheckBox;
class QChart;
class QChartView;
class QComboBox;
class QDoubleSpinBox;
class QGridLayout;
class QLabel;
class QLineEdit;
class QLineSeries;
class QProgressBar;
class QPushButton;
class QSlider;
class QTableWidget;
class QTimer;
class QValueAxis;

namespace hapticon::ui {

class EngineController;
class MainWindow;

class TuningPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "tuning";
  static constexpr int kPlotCount = 3;  // q̂, q̂̇, q̂̈

  explicit TuningPanel(EngineController& controller, QWidget* parent = nullptr);
  ~TuningPanel() override;

  TuningSession& session() { return session_; }
  QUndoStack& undoStack() { return session_.undoStack(); }

  // The slot whose parameters the sliders show (-1 primary).
  int tunedSlot() const { return tuned_slot_; }
  void setTunedSlot(int slot);
  // The plotted and scored joint (0-based, 0..6).
  void setJoint(int joint);
  int joint() const { return joint_; }
  void setWindow(double seconds);
  double window() const { return feed_.window(); }

  // The editors of a parameter of the tuned slot (nullptr if it has none).
  QSlider* slider(const std::string& key) const;
  QLineEdit* entry(const std::string& key) const;
  // Commits the entry's text as the operator pressing Enter does; returns the error shown, or
  // an empty string.
  QString commitEntry(const std::string& key);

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
  QString lastAutotuneError() const { return autotune_error_; }

  // Redraws the plots and, when `score`, the score table (timers call them while visible).
  void refresh(bool force = false);
  void refreshScores();
  QTableWidget* scoreTable() const { return score_table_; }
  const HistoryPlotFeed& feed() const { return feed_; }
  // The last message shown under the controls.
  QString statusText() const;

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  struct Row {
    core::ParameterInfo info;
    QSlider* slider = nullptr;
    QCheckBox* check = nullptr;
    QLineEdit* edit = nullptr;
    QPushButton* reset = nullptr;
  };
  struct AutotuneOutcome {
    core::AutotuneResult result;
    QString error;
  };

  QWidget* buildEstimatorBox();
  QWidget* buildParameterBox();
  QWidget* buildPresetBox();
  QWidget* buildAutotuneBox();
  QWidget* buildPlots();
  void rebuildEstimatorChoice();
  void rebuildParameterRows();
  void syncParameterValues();
  void rebuildPlotSeries();
  void syncColumns();
  void applyAxes(int plot);
  void showMessage(const QString& text, bool error);
  void onAutotuneFinished();
  void refreshPresetList();
  const Row* row(const std::string& key) const;

  EngineController& controller_;
  TuningSession session_;
  HistoryPlotFeed feed_{kPlotCount};
  int tuned_slot_ = -1;
  int joint_ = 0;
  bool updating_ = false;  // widgets being set from the session: no edits
  std::uint64_t drag_ = 0;

  QComboBox* primary_box_ = nullptr;
  QWidget* compare_box_ = nullptr;
  std::vector<QCheckBox*> compare_checks_;
  QComboBox* tune_box_ = nullptr;
  QGridLayout* param_grid_ = nullptr;
  std::vector<Row> rows_;
  QPushButton* undo_button_ = nullptr;
  QPushButton* redo_button_ = nullptr;
  QPushButton* reset_filter_button_ = nullptr;
  QComboBox* preset_box_ = nullptr;
  std::vector<core::EstimatorPreset> presets_;
  QDoubleSpinBox* autotune_seconds_ = nullptr;
  QPushButton* autotune_button_ = nullptr;
  QPushButton* autotune_cancel_ = nullptr;
  QProgressBar* autotune_progress_ = nullptr;
  QLabel* autotune_label_ = nullptr;
  QLabel* status_label_ = nullptr;
  QComboBox* joint_box_ = nullptr;
  QComboBox* window_box_ = nullptr;
  QPushButton* pause_button_ = nullptr;
  std::array<QChart*, kPlotCount> charts_{};
  std::array<QValueAxis*, kPlotCount> x_axes_{};
  std::array<QValueAxis*, kPlotCount> y_axes_{};
  std::array<std::vector<QLineSeries*>, kPlotCount> series_;
  QTableWidget* score_table_ = nullptr;
  QTimer* score_timer_ = nullptr;
  QTimer* progress_timer_ = nullptr;

  QFutureWatcher<AutotuneOutcome> autotune_watcher_;
  std::shared_ptr<std::atomic<bool>> autotune_cancel_flag_;
  std::shared_ptr<std::atomic<double>> autotune_fraction_;
  int autotune_slot_ = -1;
  std::string autotune_estimator_;
  int autotune_grid_ = 7;
  int autotune_refine_ = 60;
  QString autotune_error_;
};

// Adds the Tuning tab to the window, and an Edit menu (before View) with the tab's Undo and
// Redo (standard shortcuts). Returns the panel.
TuningPanel* addTuningPanel(MainWindow& window, EngineController& controller);

}  // namespace hapticon::ui
