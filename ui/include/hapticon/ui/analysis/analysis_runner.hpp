// SPDX-License-Identifier: MIT
#pragma once
// AnalysisRunner: runs one core analysis (core/analysis/analysis.hpp) at a time on a worker std::thread it
// owns, and reports progress, completion and failure on the GUI thread. The view models of the
// Workspace, Accuracy and Springs tabs each own one.
//
// Threads: every public function and every signal is GUI-thread only. The Work function given to
// start() runs on the worker thread; the Commit function it returns runs on the GUI thread (queued
// to this object) just before finished() is emitted. Progress is read from the AnalysisControl
// atomics by a QTimer on the GUI thread. The destructor cancels a running analysis and joins it.

#include <QObject>
#include <QString>
#include <QTimer>
#include <functional>
#include <memory>
#include <thread>

#include "hapticon/core/analysis/analysis.hpp"

namespace hapticon::ui {

class AnalysisRunner : public QObject {
  Q_OBJECT

 public:
  // Returned by Work (worker thread), called on the GUI thread to publish the result.
  using Commit = std::function<void()>;
  using Work = std::function<Commit(core::AnalysisControl&)>;

  explicit AnalysisRunner(QObject* parent = nullptr);
  ~AnalysisRunner() override;
  AnalysisRunner(const AnalysisRunner&) = delete;
  AnalysisRunner& operator=(const AnalysisRunner&) = delete;

  // Starts `work` on the worker thread. Returns false (and does nothing) while a run is busy.
  bool start(Work work);
  // Asks the running analysis to stop after its current blocks (no effect when idle).
  void cancel();
  bool busy() const { return busy_; }
  // Fraction of the samples evaluated, 0..1 (1 after a completed run).
  double progress() const { return progress_; }
  // Message of the last failed run (empty after a successful one).
  QString lastError() const { return error_; }

 signals:
  void busyChanged(bool busy);
  void progressChanged(double fraction);
  // The run ended and its Commit has been applied; `cancelled` when it was stopped early.
  void finished(bool cancelled);
  // The analysis threw (e.g. std::invalid_argument for a bad setting); nothing was committed.
  void failed(const QString& message);

 private:
  void poll();
  void complete(const Commit& commit, const QString& error);
  void joinWorker();

  std::unique_ptr<core::AnalysisControl> control_;
  std::thread worker_;
  QTimer poll_timer_;
  bool busy_ = false;
  double progress_ = 0.0;
  QString error_;
};

}  // namespace hapticon::ui
