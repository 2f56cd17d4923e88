// SPDX-License-Identifier: MIT
#pragma once
// TuningAutotuneBox: the Tuning tab's auto-tune group (docs/console.md, "Tuning"): tunes an
// estimator slot from the last N seconds of measured positions and torques (core::autotune on a
// worker thread) with a progress bar and Cancel; the result is one undoable change of the
// session.
//
// Threads: GUI thread; the auto-tune runs on a QtConcurrent worker with its own copies of the
// device model and the samples, and reports back through a QFutureWatcher.

#include <QFutureWatcher>
#include <QGroupBox>
#include <atomic>
#include <memory>
#include <string>

#include "hapticon/core/estimation/autotune.hpp"

class QDoubleSpinBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QTimer;

namespace hapticon::ui {

class EngineController;
class TuningSession;

class TuningAutotuneBox : public QGroupBox {
  Q_OBJECT

 public:
  TuningAutotuneBox(EngineController& controller, TuningSession& session,
                    QWidget* parent = nullptr);
  ~TuningAutotuneBox() override;  // cancels a running auto-tune and waits for it

  // Auto-tune of `slot`'s estimator from the last `seconds` of the history. Returns an empty
  // string when started, else the error (also sent as a message). The budget is for tests.
  QString start(int slot, double seconds);
  void cancel();
  bool running() const;
  void setBudget(int grid_points, int max_refine_evaluations);
  // The last auto-tune's outcome ("" while none finished) and its error.
  QString lastError() const { return error_; }
  // Enables the start button.
  void setStartEnabled(bool on);

 signals:
  // The start button was pressed, for the last `seconds` (the owner knows the tuned slot).
  void startRequested(double seconds);
  // A message for the tab's status line.
  void message(const QString& text, bool error);

 private:
  struct Outcome {
    core::AutotuneResult result;
    QString error;
  };

  void onFinished();
  QString fail(const QString& error);

  EngineController& controller_;
  TuningSession& session_;

  QDoubleSpinBox* seconds_ = nullptr;
  QPushButton* start_button_ = nullptr;
  QPushButton* cancel_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* label_ = nullptr;
  QTimer* progress_timer_ = nullptr;

  QFutureWatcher<Outcome> watcher_;
  std::shared_ptr<std::atomic<bool>> cancel_flag_;
  std::shared_ptr<std::atomic<double>> fraction_;
  int slot_ = -1;
  std::string estimator_;
  int grid_ = 7;
  int refine_ = 60;
  QString error_;
};

}  // namespace hapticon::ui
