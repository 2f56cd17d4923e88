// SPDX-License-Identifier: MIT
// The e-stop from anywhere (docs/console.md, "The emergency stop"): with force on, every dialog
// the console can show is opened from its own button or menu entry, and inside it F12 and the
// dialog's red button each stop the device in the next cycle with zero torque. The dialogs are
// found, not listed: every action and button whose text ends in "…" (the console's mark of "a
// dialog follows"), the Help menu's boxes, and what each leads to (the overwrite confirmation,
// the error boxes of a file that cannot be written or read).
#include <gtest/gtest.h>

#include <QAbstractButton>
#include <QAction>
#include <QDir>
#include <QFile>
#include <QFileDialog>
#include <QMenu>
#include <QMessageBox>
#include <QTemporaryDir>
#include <QTest>
#include <QToolButton>
#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/console.hpp"
#include "hapticon/ui/shell/device_console.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "modal_probe.hpp"
#include "qt_app.hpp"
#include "stepped_sim.hpp"

namespace hapticon::ui {
namespace {

const QChar kEllipsis(0x2026);

class EstopDialogs : public ::testing::Test {
 protected:
  EstopDialogs() : session_(core::referenceDevice()), window_(session_) {
    addStandardPanels(window_, session_);
    controller_ = findEngineController(window_);
    existing_ = dir_.filePath(QStringLiteral("existing.txt"));
    bad_ = dir_.filePath(QStringLiteral("not-a-description.json"));
    for (const QString& path : {existing_, bad_}) {
      QFile f(path);
      EXPECT_TRUE(f.open(QIODevice::WriteOnly));
      f.write("{ not json\n");
    }
    missing_dir_ = dir_.filePath(QStringLiteral("no-such-folder"));
  }
  ~EstopDialogs() override {
    if (controller_ != nullptr) controller_->disconnectDevice();
  }

  // Force on, with a joint spring away from the pose so that the torque is not zero.
  void arm() {
    EngineController& c = *controller_;
    if (c.status().state == core::DeviceState::Fault) {
      ASSERT_EQ(c.resetFault().toStdString(), "");
      c.runCycles(2);
    }
    core::ControlParams p;
    p.spring_mode = core::SpringMode::Joint;
    p.joint_setpoint = c.latest().q_meas + core::Vec7::Constant(0.2);
    p.joint_stiffness = core::Vec7::Constant(0.4);
    ASSERT_TRUE(c.engine()->setControlParams(p).posted());
    ASSERT_EQ(c.enableForce(true).toStdString(), "");
    c.runCycles(3);
    ASSERT_TRUE(c.status().force_enabled) << c.status().last_error.toStdString();
    ASSERT_GT(c.latest().tau.cwiseAbs().maxCoeff(), 0.01);
  }

  // One cycle after `press`: fault by e-stop, force off, every torque zero.
  void expectStopsBy(const std::string& what, const std::function<void()>& press) {
    arm();
    EngineController& c = *controller_;
    const std::uint64_t faults = c.status().fault_count;
    press();
    c.runCycles(1);
    EXPECT_EQ(c.status().fault_count, faults + 1) << what << ": one press, one stop";
    EXPECT_EQ(c.status().state, core::DeviceState::Fault) << what;
    EXPECT_FALSE(c.status().force_enabled) << what;
    EXPECT_TRUE(c.status().has_last_fault && c.status().last_fault.code == core::FaultCode::EStop)
        << what;
    for (int j = 0; j < core::kAllJoints; ++j)
      EXPECT_EQ(c.latest().tau(j), 0.0) << what << ", joint " << j + 1;
  }

  // Inside a dialog (the probe's act): F12 and the red button stop; then the dialog is answered
  // so that it leads to the next one, if any.
  void actInside(QWidget& dialog, int visits) {
    const std::string title = dialog.windowTitle().toStdString();
    if (visits == 0) {
      QWidget* focus = dialog.focusWidget() != nullptr ? dialog.focusWidget() : &dialog;
      expectStopsBy(title + ": F12", [focus] { QTest::keyClick(focus, Qt::Key_F12); });
      auto* button = dialog.findChild<QToolButton*>(QStringLiteral("dialogEmergencyStopButton"));
      EXPECT_NE(button, nullptr) << title << ": no e-stop button";
      if (button != nullptr) {
        EXPECT_TRUE(button->isVisible()) << title;
        expectStopsBy(title + ": its button",
                      [button] { QTest::mouseClick(button, Qt::LeftButton); });
      }
    }
    answer(dialog, visits);
  }

  // A save dialog: first an existing file (the overwrite confirmation, answered No), then a file
  // in a missing folder (the console's "not written" box); an open dialog: a file that is not
  // what the console reads (its "cannot load" box); a message box: No if it asks, else OK.
  void answer(QWidget& dialog, int visits) {
    auto queued = [&dialog](const char* slot) {
      QMetaObject::invokeMethod(&dialog, slot, Qt::QueuedConnection);
    };
    if (auto* files = qobject_cast<QFileDialog*>(&dialog)) {
      const bool save = files->acceptMode() == QFileDialog::AcceptSave;
      if (visits >= (save ? 2 : 1)) return queued("reject");
      files->selectFile(save && visits == 0 ? existing_
                        : save              ? QDir(missing_dir_).filePath(QStringLiteral("x"))
                                            : bad_);
      return queued("accept");
    }
    if (auto* box = qobject_cast<QMessageBox*>(&dialog)) {
      if (QAbstractButton* no = box->button(QMessageBox::No)) {
        QMetaObject::invokeMethod(no, "click", Qt::QueuedConnection);
        return;
      }
      return queued("accept");
    }
    queued("reject");
  }

  // Opens what `open` opens and waits (on the condition, bounded) until no dialog is left.
  void openAndClose(const std::function<void()>& open) {
    open();
    for (int i = 0; i < 100000 && QApplication::activeModalWidget() != nullptr; ++i)
      QApplication::processEvents(QEventLoop::AllEvents, 5);
    EXPECT_EQ(QApplication::activeModalWidget(), nullptr);
  }

  QApplication& app_ = test::qtApp();  // first: widgets need it
  DeviceSession session_;
  MainWindow window_;
  EngineController* controller_ = nullptr;
  QTemporaryDir dir_;
  QString existing_, bad_, missing_dir_;
};

// What opens a dialog: the actions and buttons marked "…", and the Help menu's boxes. Buttons of
// a tool bar are their actions; the two that need a finished run (the calibration's Save as…
// and the springs' Write…) say why instead until then, and are opened, F12 pressed in them, in
// their panels' tests (test_calibration_panel.cpp, test_analysis_views.cpp).
struct Opener {
  std::string name;
  std::function<void()> open;
};

std::vector<Opener> dialogOpeners(MainWindow& window) {
  std::vector<Opener> out;
  std::set<QAction*> actions;
  for (QAction* a : window.findChildren<QAction*>()) {
    const bool marked = a->text().endsWith(kEllipsis);
    const bool about = a->text().startsWith(QStringLiteral("&About")) ||
                       a->text().startsWith(QStringLiteral("About"));
    if ((marked || about) && !a->isSeparator() && actions.insert(a).second) {
      out.push_back({"action " + a->text().toStdString(), [a] {
                       if (a->isEnabled())
                         a->trigger();
                       else
                         emit a->triggered(false);
                     }});
    }
  }
  for (QAbstractButton* b : window.findChildren<QAbstractButton*>()) {
    auto* tool = qobject_cast<QToolButton*>(b);
    if ((tool != nullptr && tool->defaultAction() != nullptr) || !b->text().endsWith(kEllipsis))
      continue;
    const QString name = b->objectName();
    if (name == QStringLiteral("calibrationSave") || b->text().startsWith(QStringLiteral("Write")))
      continue;
    out.push_back({"button " + (name.isEmpty() ? b->text() : name).toStdString(), [b] {
                     if (b->isEnabled())
                       b->click();
                     else
                       emit b->clicked(false);
                   }});
  }
  return out;
}

TEST_F(EstopDialogs, F12AndTheRedButtonStopFromInsideEveryDialog) {
  ASSERT_NE(controller_, nullptr);
  window_.resize(1600, 1000);
  window_.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window_));
  ASSERT_EQ(controller_->connectDevice(test::steppedStaticSim()).toStdString(), "");
  controller_->runCycles(20);
  // The main window itself: F12 and Esc.
  expectStopsBy("main window: F12", [this] { QTest::keyClick(&window_, Qt::Key_F12); });
  expectStopsBy("main window: Esc", [this] { QTest::keyClick(&window_, Qt::Key_Escape); });

  test::ModalProbe probe([this](QWidget& d, int visits) { actInside(d, visits); });
  const std::vector<Opener> openers = dialogOpeners(window_);
  EXPECT_GE(openers.size(), 12u);
  QStringList all;
  for (const Opener& o : openers) {
    SCOPED_TRACE(o.name);
    probe.clear();
    openAndClose(o.open);
    EXPECT_FALSE(probe.seen().isEmpty()) << o.name << " opened no dialog";
    all << probe.seen();
  }
  // What the files chosen lead to: the error boxes, the About boxes, and the overwrite
  // confirmation (it carries its file dialog's title, so each save dialog is seen twice).
  for (const char* title :
       {"Cannot load device description", "Screenshot not saved", "Recording not started",
        "Export failed", "Import failed", "About Hapticon", "About Qt", "Load estimator preset",
        "Save estimator preset", "Export candump log"}) {
    EXPECT_TRUE(all.contains(QString::fromLatin1(title)))
        << title << " not among: " << all.join(QStringLiteral(", ")).toStdString();
  }
  EXPECT_GE(all.count(QStringLiteral("Save screenshot")), 2)
      << all.join(QStringLiteral(", ")).toStdString();
}

}  // namespace
}  // namespace hapticon::ui
