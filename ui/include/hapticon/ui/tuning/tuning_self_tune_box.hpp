// SPDX-License-Identifier: MIT
#pragma once
// TuningSelfTuneBox: the Tuning tab's "Self-tuning" group (docs/console.md, "Tuning"). For the
// tuned estimator: a "Self-tuning" check box bound to its `adapt` parameter (off: the values stay
// where they are), "Release all" (every pinned adaptive key back to the self-tuning), the
// engine's "Adapt during force output" setting, and a status line from the primary's telemetry
// ("self-tuning: 3 tunes, last at t = 12.0 s, held (force output on)").
//
// Threads: GUI thread only.

#include <QGroupBox>
#include <functional>

class QCheckBox;
class QLabel;
class QPushButton;

namespace hapticon::ui {

class TuningSession;

class TuningSelfTuneBox : public QGroupBox {
  Q_OBJECT

 public:
  // `tuned_slot` gives the slot the Parameters group shows (-1 primary).
  TuningSelfTuneBox(TuningSession& session, std::function<int()> tuned_slot,
                    QWidget* parent = nullptr);

  // Sets the widgets from the session (the tuned slot may have changed).
  void refresh();
  QString statusText() const;

 signals:
  void message(const QString& text, bool error);

 private:
  TuningSession& session_;
  std::function<int()> tuned_slot_;
  bool updating_ = false;
  QCheckBox* adapt_ = nullptr;
  QCheckBox* with_force_ = nullptr;
  QPushButton* release_all_ = nullptr;
  QLabel* status_ = nullptr;
};

}  // namespace hapticon::ui
