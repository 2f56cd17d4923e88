// SPDX-License-Identifier: MIT
#pragma once
// TuningScoreTable: the Tuning tab's live score table (docs/console.md, "Tuning"), one row per
// running estimator over the plotted window of one joint: RMSE and lag against the truth when
// known, mean NIS with its chi-square 95 % bounds (red outside) and innovation whiteness (share
// of autocorrelation lags 1..20 outside +-1.96/sqrt N; red above 20 %). The scores come from
// scoreSlot (tuning_model.hpp); the table only shows them.
//
// Threads: GUI thread only.

#include <QTableWidget>

namespace hapticon::ui {

class TelemetryHistory;
class TuningSession;

class TuningScoreTable : public QTableWidget {
  Q_OBJECT

 public:
  explicit TuningScoreTable(QWidget* parent = nullptr);

  // Scores every active slot of `session` on `joint` (0-based) over the last `window_s` of
  // `history`, recorded at `rate_hz`.
  void showScores(const TelemetryHistory& history, const TuningSession& session, int joint,
                  double window_s, double rate_hz);

 private:
  void setCell(int row, int column, const QString& text, const QString& tip = {},
               const QColor& background = {});
};

}  // namespace hapticon::ui
