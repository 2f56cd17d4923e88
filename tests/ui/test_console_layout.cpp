// SPDX-License-Identifier: MIT
// The console window at its minimum size and at 1920x1080 (offscreen): the emergency stop is
// on screen, one click away and working on every tab, whatever the tool bar overflows.
#include <gtest/gtest.h>

#include <QAction>
#include <QApplication>
#include <QTest>
#include <QToolBar>
#include <QToolButton>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/console.hpp"
#include "hapticon/ui/shell/device_console.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings steppedSim() {
  ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = 1000.0;
  s.config.seed = 3;
  s.config.options["scenario"] = "operator";
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  return s;
}

class ConsoleLayout : public ::testing::TestWithParam<QSize> {
 protected:
  ConsoleLayout() : session_(core::referenceDevice()), window_(session_) {
    addStandardPanels(window_, session_);
    controller_ = findEngineController(window_);
  }
  ~ConsoleLayout() override {
    if (controller_ != nullptr) controller_->disconnectDevice();
    EXPECT_TRUE(warnings_.warnings().isEmpty())
        << warnings_.warnings().join(QStringLiteral("\n")).toStdString();
  }

  // The window at `size`, or at its minimum when `size` is empty.
  void showAt(QSize size) {
    window_.resize(size.isEmpty() ? window_.minimumSizeHint() : size);
    window_.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&window_));
  }

  QApplication& app_ = test::qtApp();  // first: widgets need it
  test::QtWarningGuard warnings_;
  DeviceSession session_;
  MainWindow window_;
  EngineController* controller_ = nullptr;
};

TEST_P(ConsoleLayout, EmergencyStopIsVisibleAndOneClickAwayOnEveryTab) {
  ASSERT_NE(controller_, nullptr);
  ASSERT_EQ(controller_->connectDevice(steppedSim()).toStdString(), "");
  controller_->runCycles(50);
  controller_->drain();
  showAt(GetParam());
  if (GetParam().isEmpty()) {
    // The minimum the console promises (docs/console.md) is no larger than 1280x800.
    EXPECT_LE(window_.width(), 1280);
    EXPECT_LE(window_.height(), 800);
  } else {
    EXPECT_EQ(window_.size(), GetParam());
  }

  QToolButton* button = window_.emergencyStopButton();
  ASSERT_NE(button, nullptr);
  EXPECT_EQ(button, window_.findChild<QToolButton*>(QStringLiteral("emergencyStopButton")));
  EXPECT_EQ(button->defaultAction(), window_.emergencyStopAction());
  // Its own place, not a tool-bar item that can go into the overflow menu.
  for (QWidget* w = button; w != nullptr; w = w->parentWidget())
    EXPECT_EQ(qobject_cast<QToolBar*>(w), nullptr);
  const QList<QKeySequence> keys = window_.emergencyStopAction()->shortcuts();
  EXPECT_TRUE(keys.contains(QKeySequence(Qt::Key_Escape)));
  EXPECT_TRUE(keys.contains(QKeySequence(Qt::Key_F12)));
  EXPECT_EQ(window_.emergencyStopAction()->shortcutContext(), Qt::ApplicationShortcut);

  for (const QString& id : window_.panelIds()) {
    ASSERT_TRUE(window_.showPanel(id));
    QApplication::processEvents();  // the tab's layout
    const QRect in_window(button->mapTo(&window_, QPoint(0, 0)), button->size());
    EXPECT_TRUE(window_.rect().contains(in_window))
        << id.toStdString() << ": button at " << in_window.x() << "," << in_window.y() << " "
        << in_window.width() << "x" << in_window.height() << " in " << window_.width() << "x"
        << window_.height();
    EXPECT_TRUE(button->isVisible()) << id.toStdString();
    EXPECT_TRUE(button->isEnabled()) << id.toStdString();
    // Not covered or clipped by anything: all of it is painted.
    EXPECT_EQ(button->visibleRegion(), QRegion(button->rect())) << id.toStdString();
    EXPECT_GE(button->width(), button->sizeHint().width()) << id.toStdString();
    EXPECT_GE(button->height(), 40) << id.toStdString();
  }

  // One click stops: the device goes to fault in the next cycle, torques to zero.
  QTest::mouseClick(button, Qt::LeftButton);
  controller_->runCycles(2);
  controller_->drain();
  EXPECT_EQ(controller_->status().state, core::DeviceState::Fault);
  ASSERT_TRUE(controller_->status().has_last_fault);
  EXPECT_EQ(controller_->status().last_fault.code, core::FaultCode::EStop);
  for (int j = 0; j < core::kAllJoints; ++j)
    EXPECT_EQ(controller_->latest().tau(j), 0.0) << "joint " << j + 1;
}

std::string sizeName(const ::testing::TestParamInfo<QSize>& info) {
  if (info.param.isEmpty()) return "Minimum";
  return std::to_string(info.param.width()) + "x" + std::to_string(info.param.height());
}

INSTANTIATE_TEST_SUITE_P(Sizes, ConsoleLayout, ::testing::Values(QSize(), QSize(1280, 800), QSize(1920, 1080)),
                         sizeName);

}  // namespace
}  // namespace hapticon::ui
