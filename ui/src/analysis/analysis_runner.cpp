// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/analysis_runner.hpp"

#include <QMetaObject>
#include <exception>
#include <utility>

namespace hapticon::ui {

AnalysisRunner::AnalysisRunner(QObject* parent) : QObject(parent) {
  poll_timer_.setInterval(50);
  connect(&poll_timer_, &QTimer::timeout, this, &AnalysisRunner::poll);
}

AnalysisRunner::~AnalysisRunner() {
  if (control_) control_->cancel = true;
  joinWorker();
}

void AnalysisRunner::joinWorker() {
  if (worker_.joinable()) worker_.join();
}

bool AnalysisRunner::start(Work work) {
  if (busy_) return false;
  joinWorker();  // a finished worker posts its result before it ends; join it before reuse
  control_ = std::make_unique<core::AnalysisControl>();
  busy_ = true;
  progress_ = 0.0;
  error_.clear();
  emit busyChanged(true);
  emit progressChanged(0.0);
  core::AnalysisControl* control = control_.get();
  worker_ = std::thread([this, control, work = std::move(work)] {
    Commit commit;
    QString error;
    try {
      commit = work(*control);
    } catch (const std::exception& e) {
      error = QString::fromUtf8(e.what());
    } catch (...) {
      error = QStringLiteral("the analysis failed with an unknown error");
    }
    // Queued to the GUI thread; discarded by Qt if this object is destroyed first (the
    // destructor joins this thread, so `this` outlives the call below).
    QMetaObject::invokeMethod(
        this, [this, commit = std::move(commit), error] { complete(commit, error); },
        Qt::QueuedConnection);
  });
  poll_timer_.start();
  return true;
}

void AnalysisRunner::cancel() {
  if (busy_ && control_) control_->cancel = true;
}

void AnalysisRunner::poll() {
  if (!control_) return;
  const std::uint64_t total = control_->total.load();
  const std::uint64_t done = control_->done.load();
  const double fraction = total > 0 ? std::min(1.0, double(done) / double(total)) : 0.0;
  if (fraction != progress_) {
    progress_ = fraction;
    emit progressChanged(progress_);
  }
}

void AnalysisRunner::complete(const Commit& commit, const QString& error) {
  joinWorker();
  poll_timer_.stop();
  const bool cancelled = control_ && control_->cancel.load();
  busy_ = false;
  if (!error.isEmpty()) {
    error_ = error;
    emit busyChanged(false);
    emit failed(error_);
    return;
  }
  if (commit) commit();
  if (!cancelled) {
    progress_ = 1.0;
  } else {
    poll();
  }
  emit progressChanged(progress_);
  emit busyChanged(false);
  emit finished(cancelled);
}

}  // namespace hapticon::ui
