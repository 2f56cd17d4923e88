// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/analysis_run_bar.hpp"

#include <QGridLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <cmath>

#include "hapticon/ui/analysis/analysis_runner.hpp"
#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

AnalysisRunBar::AnalysisRunBar(AnalysisRunner& runner, QWidget* parent)
    : QWidget(parent), runner_(runner) {
  auto* grid = new QGridLayout(this);
  grid->setContentsMargins(0, 0, 0, 0);
  run_ = new QPushButton(QStringLiteral("Run"), this);
  cancel_ = new QPushButton(QStringLiteral("Cancel"), this);
  cancel_->setEnabled(false);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setValue(0);
  progress_->setFormat(QStringLiteral("%p %"));
  status_ = new QLabel(QStringLiteral("Not run yet."), this);
  status_->setWordWrap(true);
  grid->addWidget(run_, 0, 0);
  grid->addWidget(cancel_, 0, 1);
  grid->addWidget(progress_, 1, 0, 1, 2);
  grid->addWidget(status_, 2, 0, 1, 2);
  connect(run_, &QPushButton::clicked, this, &AnalysisRunBar::runRequested);
  connect(cancel_, &QPushButton::clicked, this, [this] { runner_.cancel(); });
  connect(&runner_, &AnalysisRunner::busyChanged, this, [this](bool busy) {
    run_->setEnabled(!busy);
    cancel_->setEnabled(busy);
    if (busy) setStatus(QStringLiteral("Running\u2026"));
  });
  connect(&runner_, &AnalysisRunner::progressChanged, this,
          [this](double f) { progress_->setValue(int(std::lround(f * 1000.0))); });
  connect(&runner_, &AnalysisRunner::finished, this, [this](bool cancelled) {
    setStatus(cancelled ? QStringLiteral("Cancelled: the views show the partial result.")
                        : QStringLiteral("Done."));
  });
  connect(&runner_, &AnalysisRunner::failed, this, [this](const QString& message) {
    setStatus(QStringLiteral("Failed: ") + message, true);
  });
}

void AnalysisRunBar::setStatus(const QString& text, bool error) {
  status_->setText(text);
  QPalette pal = status_->palette();
  pal.setColor(QPalette::WindowText, error ? palette::kError : palette::kAxis);
  status_->setPalette(pal);
}

}  // namespace hapticon::ui
