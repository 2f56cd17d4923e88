// SPDX-License-Identifier: MIT
// The Device tab's loop timing: achieved rate, missed deadlines and skipped periods shown, and a
// warning exactly when a real-time loop runs more than 1 % below its set rate.

#include <gtest/gtest.h>

#include <QLabel>

#include "hapticon/ui/device/loop_timing_view.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

ControllerStatus running(double set_hz, double achieved_hz) {
  ControllerStatus s;
  s.connected = true;
  s.running = true;
  s.rate_hz = set_hz;
  s.achieved_rate_hz = achieved_hz;
  s.cycles = 38530;
  s.missed_deadlines = 12;
  s.skipped_periods = 1470;
  s.scheduler = "SCHED_OTHER (EPERM)";
  return s;
}

TEST(LoopTiming, WarnsOnlyBeyondOnePercentBelowTheSetRate) {
  // The loop: 3853 Hz at a set 4000 Hz is 3.7 % low.
  EXPECT_TRUE(loopRateLow(running(4000.0, 3853.0), true));
  EXPECT_TRUE(loopRateLow(running(4000.0, 0.989 * 4000.0), true));
  EXPECT_FALSE(loopRateLow(running(4000.0, 0.991 * 4000.0), true));
  EXPECT_FALSE(loopRateLow(running(4000.0, 4001.0), true));
  EXPECT_FALSE(loopRateLow(running(4000.0, 0.0), true)) << "no rate measured yet";
  // Free run and stepped mode run in simulated time: no wall-clock rate to fall short of.
  EXPECT_FALSE(loopRateLow(running(4000.0, 2000.0), false));
  EXPECT_TRUE(loopRateWarning(running(4000.0, 3853.0), true).contains(QStringLiteral("3.7 %")));
}

TEST(LoopTiming, TheViewShowsSkippedPeriodsAndTheWarning) {
  test::qtApp();
  LoopTimingView view;
  view.resize(400, 300);
  view.show();
  view.display(running(4000.0, 3853.0), true, true);
  const QString table = view.table()->text();
  EXPECT_TRUE(table.contains(QStringLiteral("Skipped periods")));
  EXPECT_TRUE(table.contains(QStringLiteral("<b>1470</b>")));
  EXPECT_TRUE(table.contains(QStringLiteral("<b>12</b> of 38530 cycles")));
  EXPECT_TRUE(table.contains(QStringLiteral("3853.0 Hz")));
  EXPECT_TRUE(view.warning()->isVisible());
  EXPECT_TRUE(view.warning()->text().contains(QStringLiteral("below the set 4000 Hz")));

  view.display(running(4000.0, 3999.0), true, true);
  EXPECT_FALSE(view.warning()->isVisible());
  EXPECT_TRUE(view.table()->text().contains(QStringLiteral("3999.0 Hz")));

  view.display(running(4000.0, 3853.0), false, true);
  EXPECT_FALSE(view.warning()->isVisible());
  EXPECT_EQ(view.table()->text(), QStringLiteral("Not connected"));
}

}  // namespace
}  // namespace hapticon::ui
