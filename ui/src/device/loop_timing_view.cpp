// SPDX-License-Identifier: MIT
// The Device tab's loop timing read-out and its rate warning.

#include "hapticon/ui/device/loop_timing_view.hpp"

#include <QVBoxLayout>

namespace hapticon::ui {

bool loopRateLow(const ControllerStatus& s, bool paced) {
  return paced && s.rate_hz > 0.0 && s.achieved_rate_hz > 0.0 &&
         s.achieved_rate_hz < (1.0 - kLoopRateTolerance) * s.rate_hz;
}

QString loopRateWarning(const ControllerStatus& s, bool paced) {
  if (!loopRateLow(s, paced)) return {};
  return QStringLiteral(
             "Loop at %1 Hz, %2 % below the set %3 Hz: it misses deadlines or skips periods. "
             "Close other programs, allow real-time scheduling (SCHED_FIFO), or set a lower "
             "rate.")
      .arg(s.achieved_rate_hz, 0, 'f', 0)
      .arg((1.0 - s.achieved_rate_hz / s.rate_hz) * 100.0, 0, 'f', 1)
      .arg(s.rate_hz, 0, 'f', 0);
}

LoopTimingView::LoopTimingView(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  warning_ = new QLabel(this);
  warning_->setObjectName(QStringLiteral("deviceLoopWarning"));
  warning_->setWordWrap(true);
  warning_->setStyleSheet(QStringLiteral("color: #c0171d; font-weight: bold;"));
  warning_->hide();
  table_ = new QLabel(this);
  table_->setObjectName(QStringLiteral("deviceTiming"));
  table_->setTextFormat(Qt::RichText);
  layout->addWidget(warning_);
  layout->addWidget(table_);
}

void LoopTimingView::display(const ControllerStatus& s, bool connected, bool paced) {
  if (!connected) {
    warning_->hide();
    table_->setText(QStringLiteral("Not connected"));
    return;
  }
  const QString warning = loopRateWarning(s, paced);
  warning_->setText(warning);
  warning_->setVisible(!warning.isEmpty());
  const QString rt = s.scheduler.rfind("SCHED_FIFO", 0) == 0
                         ? QStringLiteral("<span style='color:#1b7a2e'>%1</span>")
                         : QStringLiteral("<span style='color:#b35900'>%1</span>");
  const QString rate =
      paced ? QStringLiteral("<b%1>%2 Hz</b> (set %3 Hz)")
                  .arg(warning.isEmpty() ? QString() : QStringLiteral(" style='color:#c0171d'"))
                  .arg(s.achieved_rate_hz, 0, 'f', 1)
                  .arg(s.rate_hz, 0, 'f', 0)
            : QStringLiteral("%1 Hz simulated time, not paced").arg(s.rate_hz, 0, 'f', 0);
  table_->setText(
      QStringLiteral(
          "<table cellspacing='2'>"
          "<tr><td>Rate achieved</td><td align='right'>%1</td></tr>"
          "<tr><td>Missed deadlines</td><td align='right'><b>%2</b> of %3 cycles</td></tr>"
          "<tr><td>Skipped periods</td><td align='right'><b>%4</b></td></tr>"
          "<tr><td>Period jitter p99</td><td align='right'><b>%5 \u00b5s</b></td></tr>"
          "<tr><td>Compute p99</td><td align='right'><b>%6 \u00b5s</b></td></tr>"
          "<tr><td>Scheduler</td><td align='right'>%7</td></tr>"
          "<tr><td>Memory lock</td><td align='right'>%8</td></tr>"
          "<tr><td>Telemetry dropped</td><td align='right'>%9</td></tr></table>")
          .arg(rate)
          .arg(s.missed_deadlines)
          .arg(s.cycles)
          .arg(s.skipped_periods)
          .arg(s.jitter_p99_us, 0, 'f', 0)
          .arg(s.compute_p99_us, 0, 'f', 0)
          .arg(rt.arg(QString::fromStdString(s.scheduler).toHtmlEscaped()))
          .arg(s.memory_locked ? QStringLiteral("locked")
                               : QStringLiteral("not locked ") +
                                     QString::fromStdString(s.memory_lock_error).toHtmlEscaped())
          .arg(s.telemetry_dropped));
}

}  // namespace hapticon::ui
