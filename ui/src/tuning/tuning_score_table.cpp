// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_score_table.hpp"

#include <QHeaderView>
#include <cmath>
#include <vector>

#include "hapticon/ui/tuning/tuning_model.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"
#include "tuning/tuning_detail.hpp"

namespace hapticon::ui {

namespace {

QString number(double v) {
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-2 || a >= 1e5)) return QString::number(v, 'e', 2);
  return QString::number(v, 'f', a < 10 ? 3 : a < 1000 ? 1 : 0);
}

}  // namespace

TuningScoreTable::TuningScoreTable(QWidget* parent) : QTableWidget(0, 8, parent) {
  setObjectName(QStringLiteral("tuningScores"));
  setHorizontalHeaderLabels(
      {QStringLiteral("estimator"), QStringLiteral("RMSE pos.\n[\u00b0]"),
       QStringLiteral("RMSE vel.\n[\u00b0/s]"), QStringLiteral("RMSE acc.\n[\u00b0/s\u00b2]"),
       QStringLiteral("lag vel.\n[ms]"), QStringLiteral("lag acc.\n[ms]"),
       QStringLiteral("NIS mean\n[95 % bounds]"), QStringLiteral("whiteness")});
  horizontalHeaderItem(6)->setToolTip(QStringLiteral(
      "Mean normalised innovation squared over the window and its chi-square 95 % bounds "
      "(dof 6 per sample); red when outside: the noise parameters do not match the data"));
  horizontalHeaderItem(7)->setToolTip(QStringLiteral(
      "Share of the autocorrelation lags 1..20 of the normalised innovations outside "
      "\u00b11.96/\u221aN (about 5 % when white); red above 20 %: the filter is mistuned"));
  verticalHeader()->setVisible(false);
  setEditTriggers(QAbstractItemView::NoEditTriggers);
  setSelectionMode(QAbstractItemView::NoSelection);
  horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  horizontalHeader()->setStretchLastSection(true);
  setMinimumHeight(110);
}

void TuningScoreTable::setCell(int row, int column, const QString& text, const QString& tip,
                               const QColor& background) {
  QTableWidgetItem* it = item(row, column);
  if (it == nullptr) {
    it = new QTableWidgetItem;
    setItem(row, column, it);
  }
  it->setText(text);
  it->setToolTip(tip);
  it->setBackground(background.isValid() ? QBrush(background) : QBrush());
  it->setTextAlignment(column == 0 ? Qt::Alignment(Qt::AlignLeft | Qt::AlignVCenter)
                                   : Qt::Alignment(Qt::AlignRight | Qt::AlignVCenter));
}

void TuningScoreTable::showScores(const TelemetryHistory& history, const TuningSession& session,
                                  int joint, double window_s, double rate_hz) {
  using detail::kRadToDeg;
  using detail::kSignalUnit;
  const std::vector<int> active = session.activeSlots();
  setRowCount(int(active.size()));
  const QColor bad(0xff, 0xcd, 0xd2);
  const QColor good(0xc8, 0xe6, 0xc9);
  for (int r = 0; r < int(active.size()); ++r) {
    const int s = active[std::size_t(r)];
    const core::WindowScore sc = scoreSlot(history, s, {joint}, window_s, rate_hz);
    setCell(r, 0, detail::slotLabel(s, session.slot(s)->estimator));
    item(r, 0)->setForeground(detail::kSlotColours[std::size_t(s + 1)]);
    const QString no_truth = QStringLiteral("no ground truth (real device), or too few samples");
    for (int k = 0; k < 3; ++k) {
      if (sc.has_truth) {
        setCell(r, 1 + k, number(kRadToDeg * sc.signal[std::size_t(k)].rmse),
                QStringLiteral("max |error| %1 %2 over %3 samples")
                    .arg(number(kRadToDeg * sc.signal[std::size_t(k)].max_abs),
                         QString::fromUtf8(kSignalUnit[std::size_t(k)]))
                    .arg(sc.signal[std::size_t(k)].samples));
      } else {
        setCell(r, 1 + k, QStringLiteral("\u2014"), no_truth);
      }
    }
    for (int k = 1; k < 3; ++k) {
      setCell(r, 3 + k,
              sc.has_truth ? QString::number(1e3 * sc.signal[std::size_t(k)].lag_s, 'f', 2)
                           : QStringLiteral("\u2014"),
              sc.has_truth
                  ? QStringLiteral("delay of the estimate behind the truth (cross-correlation)")
                  : no_truth);
    }
    if (sc.has_nis) {
      const bool ok = sc.nis.consistent();
      setCell(r, 6,
              QStringLiteral("%1 [%2, %3]")
                  .arg(number(sc.nis.mean), number(sc.nis.lo), number(sc.nis.hi)),
              QStringLiteral("%1 samples, dof %2: %3")
                  .arg(sc.nis.samples)
                  .arg(sc.nis.dof)
                  .arg(ok ? QStringLiteral("consistent")
                       : sc.nis.mean > sc.nis.hi
                           ? QStringLiteral("above the bounds: the filter is over-confident "
                                            "(noise parameters too small)")
                           : QStringLiteral("below the bounds: the filter is too cautious (noise "
                                            "parameters too large)")),
              ok ? good : bad);
    } else {
      setCell(r, 6, QStringLiteral("n/a"), QStringLiteral("this estimator has no innovation"));
    }
    if (sc.has_whiteness) {
      const bool ok = sc.whiteness_outside <= 0.2;
      setCell(r, 7, QStringLiteral("%1 % outside").arg(100.0 * sc.whiteness_outside, 0, 'f', 0),
              QStringLiteral("largest |\u03c1| %1 against the band %2, %3 samples")
                  .arg(number(sc.whiteness_max_rho), number(sc.whiteness_bound))
                  .arg(sc.innovation_samples),
              ok ? good : bad);
    } else {
      setCell(r, 7, QStringLiteral("n/a"), QStringLiteral("this estimator has no innovation"));
    }
  }
}

}  // namespace hapticon::ui
