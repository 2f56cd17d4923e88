// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_autotune_box.hpp"

#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>
#include <algorithm>
#include <cmath>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"

namespace hapticon::ui {

TuningAutotuneBox::TuningAutotuneBox(EngineController& controller, TuningSession& session,
                                     QWidget* parent)
    : QGroupBox(QStringLiteral("Auto-tune (no ground truth needed)"), parent),
      controller_(controller),
      session_(session) {
  auto* v = new QVBoxLayout(this);
  auto* h = new QHBoxLayout;
  start_button_ = new QPushButton(QStringLiteral("Auto-tune from last"));
  start_button_->setObjectName(QStringLiteral("tuningAutotune"));
  start_button_->setToolTip(QStringLiteral(
      "Choose the tuned estimator's noise parameters from the recorded measured positions and "
      "torques of the last N seconds (core::autotune); the result is one undoable change"));
  seconds_ = new QDoubleSpinBox;
  seconds_->setObjectName(QStringLiteral("tuningAutotuneSeconds"));
  seconds_->setRange(1.5, 30.0);
  seconds_->setDecimals(1);
  seconds_->setValue(5.0);
  seconds_->setSuffix(QStringLiteral(" s"));
  cancel_button_ = new QPushButton(QStringLiteral("Cancel"));
  cancel_button_->setObjectName(QStringLiteral("tuningAutotuneCancel"));
  cancel_button_->setEnabled(false);
  h->addWidget(start_button_);
  h->addWidget(seconds_);
  h->addStretch(1);
  h->addWidget(cancel_button_);
  v->addLayout(h);
  progress_ = new QProgressBar;
  progress_->setObjectName(QStringLiteral("tuningAutotuneProgress"));
  progress_->setRange(0, 1000);
  progress_->setValue(0);
  progress_->setTextVisible(true);
  progress_->setFormat(QStringLiteral("%p %"));
  v->addWidget(progress_);
  label_ =
      new QLabel(QStringLiteral("Runs the estimator over the recorded samples "
                                "many times; the engine is not disturbed."));
  label_->setObjectName(QStringLiteral("tuningAutotuneResult"));
  label_->setWordWrap(true);
  v->addWidget(label_);
  connect(start_button_, &QPushButton::clicked, this,
          [this] { emit startRequested(seconds_->value()); });
  connect(cancel_button_, &QPushButton::clicked, this, &TuningAutotuneBox::cancel);

  progress_timer_ = new QTimer(this);
  progress_timer_->setInterval(100);
  connect(progress_timer_, &QTimer::timeout, this, [this] {
    if (fraction_) progress_->setValue(int(std::lround(1000.0 * fraction_->load())));
  });
  connect(&watcher_, &QFutureWatcher<Outcome>::finished, this, &TuningAutotuneBox::onFinished);
}

TuningAutotuneBox::~TuningAutotuneBox() {
  if (cancel_flag_) cancel_flag_->store(true);
  watcher_.waitForFinished();
}

void TuningAutotuneBox::setBudget(int grid_points, int max_refine_evaluations) {
  grid_ = std::max(2, grid_points);
  refine_ = std::max(0, max_refine_evaluations);
}

bool TuningAutotuneBox::running() const {
  return watcher_.isRunning();
}

void TuningAutotuneBox::setStartEnabled(bool on) {
  start_button_->setEnabled(on);
}

QString TuningAutotuneBox::fail(const QString& error) {
  error_ = error;
  label_->setText(
      QStringLiteral("<span style='color:#c62828'>%1</span>").arg(error.toHtmlEscaped()));
  emit message(error, true);
  return error;
}

QString TuningAutotuneBox::start(int slot, double seconds) {
  if (running()) return fail(QStringLiteral("an auto-tune is already running"));
  core::Engine* e = controller_.engine();
  if (e == nullptr) return fail(QStringLiteral("auto-tune: not connected"));
  const TuningSession::Slot* sl = session_.slot(slot);
  if (sl == nullptr) return fail(QStringLiteral("auto-tune: no estimator chosen"));
  std::vector<core::EstimatorInput> input = autotuneInput(controller_.history(), seconds);
  const double rate = e->options().rate_hz;
  const std::size_t need = std::size_t(std::ceil(1.0 * rate));  // two 0.5 s warm-ups
  if (input.size() < need) {
    return fail(QStringLiteral("auto-tune: %1 samples recorded in the last %2 s, expected at "
                               "least %3 (%4 s at %5 Hz); let the device run longer")
                    .arg(input.size())
                    .arg(seconds)
                    .arg(need)
                    .arg(double(need) / rate)
                    .arg(rate));
  }
  core::AutotuneOptions options;
  options.estimator = sl->estimator;
  for (std::size_t i = 0; i < sl->schema.size(); ++i)
    options.start[sl->schema[i].key] = sl->values[i];
  options.grid_points = grid_;
  options.max_refine_evaluations = refine_;
  cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  fraction_ = std::make_shared<std::atomic<double>>(0.0);
  options.cancel = cancel_flag_.get();
  std::shared_ptr<std::atomic<double>> fraction = fraction_;
  std::shared_ptr<std::atomic<bool>> cancel = cancel_flag_;
  options.progress = [fraction](double f) { fraction->store(f); };
  slot_ = slot;
  estimator_ = sl->estimator;
  error_.clear();
  const core::DeviceModel model = e->model();
  watcher_.setFuture(
      QtConcurrent::run([model, rate, options, cancel, input = std::move(input)]() -> Outcome {
        (void)cancel;  // keeps the flag alive while the worker polls it
        Outcome out;
        try {
          out.result = core::autotune(model, rate, input, options);
        } catch (const std::exception& ex) {
          out.error = QString::fromUtf8(ex.what());
        }
        return out;
      }));
  start_button_->setEnabled(false);
  cancel_button_->setEnabled(true);
  progress_->setValue(0);
  label_->setText(QStringLiteral("Tuning %1 on %2 s of measurements\u2026")
                      .arg(QString::fromStdString(estimator_))
                      .arg(seconds));
  progress_timer_->start();
  return {};
}

void TuningAutotuneBox::cancel() {
  if (cancel_flag_) cancel_flag_->store(true);
}

void TuningAutotuneBox::onFinished() {
  progress_timer_->stop();
  cancel_button_->setEnabled(false);
  start_button_->setEnabled(session_.connected());
  const Outcome out = watcher_.result();
  progress_->setValue(out.error.isEmpty() ? 1000 : 0);
  if (!out.error.isEmpty()) {
    fail(QStringLiteral("auto-tune failed: ") + out.error);
    return;
  }
  const core::AutotuneResult& r = out.result;
  if (r.cancelled) {
    error_ = QStringLiteral("auto-tune cancelled after %1 filter runs; nothing applied")
                 .arg(r.evaluations);
    label_->setText(error_);
    emit message(error_, false);
    return;
  }
  std::vector<TuningChange> changes;
  QStringList text;
  for (const auto& [key, value] : r.parameters) {
    changes.push_back(TuningChange{slot_, estimator_, key, 0.0, value});
    auto init = r.initial.find(key);
    text << QStringLiteral("%1 %2 \u2192 %3")
                .arg(QString::fromStdString(key),
                     init != r.initial.end() ? formatParameterValue(init->second)
                                             : QStringLiteral("?"),
                     formatParameterValue(value));
  }
  const QString error = session_.setValues(
      QStringLiteral("auto-tune %1").arg(QString::fromStdString(estimator_)), std::move(changes));
  if (!error.isEmpty()) {
    fail(QStringLiteral("auto-tune result not applied: ") + error);
    return;
  }
  label_->setText(QStringLiteral("Applied to %1 (%2 filter runs, %3 samples): %4. Undo "
                                 "reverts it.")
                      .arg(QString::fromStdString(estimator_))
                      .arg(r.evaluations)
                      .arg(r.samples)
                      .arg(text.join(QStringLiteral(", "))));
  emit message(QStringLiteral("auto-tune result applied (one undo step)"), false);
}

}  // namespace hapticon::ui
