// SPDX-License-Identifier: MIT
#pragma once
// The Device tab's "Loop timing": the loop's achieved rate against the set one, its missed
// deadlines and skipped periods, the jitter and compute time, the scheduler and memory lock,
// with a warning when a real-time loop runs more than 1 % below its set rate (a loop that skips
// periods or overruns its deadlines delivers fewer cycles than the operator asked for).

#include <QLabel>
#include <QString>
#include <QWidget>

#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

// The rate shortfall the warning starts at (a fraction of the set rate).
inline constexpr double kLoopRateTolerance = 0.01;

// A paced loop (real-time mode, EngineMode::RealTime: free run and stepped mode run in simulated
// time) whose achieved rate has been measured and is more than 1 % below the set one.
bool loopRateLow(const ControllerStatus& s, bool paced);
// "Loop at 3853 Hz, 3.7 % below the set 4000 Hz: ..." when loopRateLow, else empty.
QString loopRateWarning(const ControllerStatus& s, bool paced);

class LoopTimingView : public QWidget {
  Q_OBJECT

 public:
  explicit LoopTimingView(QWidget* parent = nullptr);
  // Shows `s` (connected) or "Not connected"; `paced` as for loopRateLow.
  void display(const ControllerStatus& s, bool connected, bool paced);
  const QLabel* table() const { return table_; }
  const QLabel* warning() const { return warning_; }

 private:
  QLabel* table_ = nullptr;
  QLabel* warning_ = nullptr;
};

}  // namespace hapticon::ui
