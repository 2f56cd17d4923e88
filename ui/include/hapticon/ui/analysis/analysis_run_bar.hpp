// SPDX-License-Identifier: MIT
#pragma once
// AnalysisRunBar: the Run / Cancel buttons, progress bar and status line shared by the analysis
// tabs. It follows an AnalysisRunner (busy, progress, finished, failed) and emits runRequested()
// when Run is pressed; Cancel sets the runner's cancel flag.
//
// Threads: GUI thread only.

#include <QWidget>

class QLabel;
class QProgressBar;
class QPushButton;

namespace hapticon::ui {

class AnalysisRunner;

class AnalysisRunBar : public QWidget {
  Q_OBJECT

 public:
  AnalysisRunBar(AnalysisRunner& runner, QWidget* parent = nullptr);
  QPushButton* runButton() const { return run_; }
  QPushButton* cancelButton() const { return cancel_; }
  QProgressBar* progressBar() const { return progress_; }
  QLabel* statusLabel() const { return status_; }
  void setStatus(const QString& text, bool error = false);

 signals:
  void runRequested();

 private:
  AnalysisRunner& runner_;
  QPushButton* run_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
};

}  // namespace hapticon::ui
