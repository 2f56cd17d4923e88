// SPDX-License-Identifier: MIT
// Widget tests of the main window and the Model panel (offscreen platform): panel API, menus,
// sliders bounded by the joint limits, the out-of-reach overlay, File -> Open errors.
#include <gtest/gtest.h>

#include <QAction>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QSignalSpy>
#include <QSlider>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>
#include <fstream>
#include <sstream>

#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/ui/shell/console.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/model/mechanism_view.hpp"
#include "hapticon/ui/model/model_panel.hpp"
#include "matrix_compare.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

std::string referencePath() {
  return std::string(HAPTICON_TEST_RESOURCE_DIR) + "/devices/reference.json";
}

std::string referenceText() {
  std::ifstream in(referencePath());
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "reference.json no longer contains " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

class MainWindowTest : public ::testing::Test {
 protected:
  MainWindowTest() : session_(core::referenceDevice()), window_(session_) {
    addStandardPanels(window_, session_);
    window_.resize(1400, 900);
    window_.show();
    model_ = qobject_cast<ModelPanel*>(window_.panel(QStringLiteral("model")));
  }
  ~MainWindowTest() override {
    EXPECT_TRUE(warnings_.warnings().isEmpty())
        << warnings_.warnings().join(QStringLiteral("\n")).toStdString();
  }

  void saveShot(const QString& name) {
    const QString dir = qEnvironmentVariable("HAPTICON_TEST_SHOT_DIR");
    if (!dir.isEmpty()) {
      QApplication::processEvents();  // let pending layout requests settle before grabbing
      EXPECT_TRUE(window_.grab().save(dir + QLatin1Char('/') + name));
    }
  }

  QString writeFile(const QString& name, const std::string& text) {
    const QString path = dir_.filePath(name);
    std::ofstream(path.toStdString()) << text;
    return path;
  }

  QApplication& app_ = test::qtApp();  // first: widgets need it
  test::QtWarningGuard warnings_;
  QTemporaryDir dir_;
  DeviceSession session_;
  MainWindow window_;
  ModelPanel* model_ = nullptr;
};

QAction* findMenu(const MainWindow& window, const QString& title) {
  for (QAction* a : window.menuBar()->actions()) {
    if (a->text().remove(QLatin1Char('&')) == title) return a;
  }
  return nullptr;
}

TEST_F(MainWindowTest, MenusToolBarAndPanelApi) {
  for (const char* title : {"File", "View", "Device", "Tools", "Help"}) {
    EXPECT_NE(findMenu(window_, QString::fromLatin1(title)), nullptr) << title;
  }
  // Disconnected: Connect and the emergency stop are available, Disconnect and force are not.
  for (QAction* a : {window_.connectAction(), window_.disconnectAction(),
                     window_.enableForceAction(), window_.emergencyStopAction()}) {
    ASSERT_NE(a, nullptr);
  }
  EXPECT_TRUE(window_.connectAction()->isEnabled());
  EXPECT_TRUE(window_.emergencyStopAction()->isEnabled());
  EXPECT_FALSE(window_.disconnectAction()->isEnabled());
  EXPECT_FALSE(window_.enableForceAction()->isEnabled());
  ASSERT_NE(model_, nullptr);
  const QStringList standard = window_.panelIds();
  ASSERT_FALSE(standard.isEmpty());
  EXPECT_EQ(standard.first(), QStringLiteral("model"));
  for (const char* id : {"device", "plots", "workspace", "accuracy", "springs"}) {
    EXPECT_TRUE(standard.contains(QString::fromLatin1(id))) << id;
  }
  EXPECT_EQ(window_.currentPanelId(), QStringLiteral("model"));

  // A later issue's panel slots in with one call and gets a View entry.
  auto* extra = new QLabel(QStringLiteral("estimation"));
  EXPECT_TRUE(window_.addPanel(QStringLiteral("estimation"), QStringLiteral("Estimation"), extra));
  EXPECT_FALSE(window_.addPanel(QStringLiteral("estimation"), QStringLiteral("Again"),
                                new QLabel(&window_)));
  EXPECT_TRUE(window_.showPanel(QStringLiteral("estimation")));
  EXPECT_EQ(window_.currentPanelId(), QStringLiteral("estimation"));
  EXPECT_FALSE(window_.showPanel(QStringLiteral("nope")));
  QMenu* view = findMenu(window_, QStringLiteral("View"))->menu();
  ASSERT_EQ(view->actions().size(), standard.size() + 1);
  view->actions().at(0)->trigger();
  EXPECT_EQ(window_.currentPanelId(), QStringLiteral("model"));
}

TEST_F(MainWindowTest, SlidersAreBoundedByTheJointLimits) {
  const core::DeviceModel& m = session_.model();
  for (int i = 0; i < 7; ++i) {
    QSlider* s = model_->slider(i);
    // Slider units are 0.1 deg.
    EXPECT_NEAR(s->minimum() / 10.0, m.limits.lower(i) * 180.0 / core::kPi, 0.1 + 1e-9);
    EXPECT_NEAR(s->maximum() / 10.0, m.limits.upper(i) * 180.0 / core::kPi, 0.1 + 1e-9);
    EXPECT_GE(s->minimum() / 10.0, m.limits.lower(i) * 180.0 / core::kPi - 1e-9);
    EXPECT_LE(s->maximum() / 10.0, m.limits.upper(i) * 180.0 / core::kPi + 1e-9);
    s->setFocus();
    QTest::keyClick(s, Qt::Key_End);
    EXPECT_NEAR(model_->viewModel().joints()(i), m.limits.upper(i), 1e-3) << "joint " << i;
    EXPECT_DOUBLE_EQ(model_->spinBox(i)->value(), s->maximum() / 10.0);
    QTest::keyClick(s, Qt::Key_Home);
    EXPECT_NEAR(model_->viewModel().joints()(i), m.limits.lower(i), 1e-3) << "joint " << i;
  }
  // Typed entry beyond the limits is clamped by the spin box.
  model_->spinBox(0)->setValue(170.0);
  EXPECT_NEAR(model_->viewModel().jointDegrees(0), 90.0, 1e-9);
  EXPECT_EQ(model_->slider(0)->value(), 900);
}

TEST_F(MainWindowTest, SliderMovesTheReadOutAsCoreComputes) {
  EXPECT_EQ(model_->handleText(), QStringLiteral("0.000  +42.000  +248.218"));
  QSignalSpy changed(model_, &ModelPanel::poseChanged);
  model_->slider(0)->setValue(300);   // joint 1 to 30 deg
  model_->slider(4)->setValue(-250);  // joint 5 to -25 deg
  EXPECT_EQ(changed.count(), 2);
  core::Vec6 q = core::Vec6::Zero();
  q(0) = 30.0 * core::kPi / 180.0;
  q(4) = -25.0 * core::kPi / 180.0;
  core::HandlePose expected;
  ASSERT_EQ(core::handleForward(session_.model(), q, expected), core::KinStatus::Ok);
  const QStringList parts = model_->handleText().split(QStringLiteral("  "));
  ASSERT_EQ(parts.size(), 3);
  for (int k = 0; k < 3; ++k) {
    const double shown = QString(parts[k]).replace(QChar(0x2212), QLatin1Char('-')).toDouble();
    EXPECT_NEAR(shown, expected.position(k) * 1000.0, 0.0005 + 1e-9) << k;
  }
  EXPECT_TRUE(model_->statusText().contains(QStringLiteral("reachable")));
  saveShot(QStringLiteral("moved.png"));
  EXPECT_FALSE(model_->frontView()->showsOverlay());
  EXPECT_TRUE(test::matricesNear(model_->frontView()->pose().handle, expected.position, 1e-12));
}

TEST_F(MainWindowTest, OutOfReachShowsTheOverlay) {
  std::string text = referenceText();
  text = replaced(text, "\"lower_deg\": [-45, -45, -45,", "\"lower_deg\": [-180, -180, -180,");
  text = replaced(text, "\"upper_deg\": [90, 90, 90,", "\"upper_deg\": [180, 180, 180,");
  ASSERT_TRUE(window_.openDeviceDescription(writeFile(QStringLiteral("wide.json"), text)));
  model_->setJointDegrees(0, -150.0);
  model_->setJointDegrees(1, -90.0);
  model_->setJointDegrees(2, 60.0);
  for (MechanismView* view : {model_->frontView(), model_->sideView()}) {
    EXPECT_TRUE(view->showsOverlay());
    EXPECT_TRUE(view->overlayText().startsWith(QStringLiteral("configuration out of reach: ")));
    EXPECT_FALSE(view->pose().delta_valid);
  }
  EXPECT_TRUE(model_->statusText().startsWith(QStringLiteral("configuration out of reach: ")));
  EXPECT_EQ(model_->handleText(), QStringLiteral("\u2014  \u2014  \u2014"));
  // The views render the state without warnings. HAPTICON_TEST_SHOT_DIR keeps the picture.
  EXPECT_FALSE(model_->frontView()->grab().isNull());
  EXPECT_FALSE(model_->sideView()->grab().isNull());
  saveShot(QStringLiteral("out_of_reach.png"));
  model_->home();
  EXPECT_FALSE(model_->frontView()->showsOverlay());
}

TEST_F(MainWindowTest, OpenMalformedFileShowsTheErrorWithoutBlocking) {
  QSignalSpy failed(&window_, &MainWindow::loadFailed);
  const QString path = writeFile(QStringLiteral("broken.json"), "{ \"delta\": [1, 2");
  EXPECT_FALSE(window_.openDeviceDescription(path));
  ASSERT_EQ(failed.count(), 1);
  const QString message = failed.at(0).at(0).toString();
  EXPECT_TRUE(message.contains(QStringLiteral("broken.json"))) << message.toStdString();
  auto* box = window_.findChild<QMessageBox*>(QStringLiteral("loadErrorBox"));
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->isVisible());
  EXPECT_EQ(box->informativeText(), message);
  box->close();
  // The previous device stays.
  EXPECT_EQ(session_.model().source, core::referenceDevice().source);
}

TEST_F(MainWindowTest, OpenValidFileUpdatesThePanelAndStatusBar) {
  std::string text = replaced(referenceText(), "\"forearm\": 0.200", "\"forearm\": 0.210");
  text = replaced(text, "\"name\": \"Hapticon reference device\"", "\"name\": \"Long forearm\"");
  const QString path = writeFile(QStringLiteral("long.json"), text);
  model_->setJointDegrees(3, 20.0);
  ASSERT_TRUE(window_.openDeviceDescription(path));
  EXPECT_EQ(model_->findChild<QLabel*>(QStringLiteral("deviceName"))->text(),
            QStringLiteral("Long forearm"));
  EXPECT_TRUE(model_->findChild<QLabel*>(QStringLiteral("deviceDelta"))
                  ->text()
                  .contains(QStringLiteral("L 210.0")));
  EXPECT_TRUE(window_.findChild<QLabel*>(QStringLiteral("statusDeviceFile"))
                  ->text()
                  .contains(QStringLiteral("long.json")));
  // Joints went home; platform height from core for the new forearm.
  EXPECT_TRUE(model_->viewModel().joints().isZero());
  core::Vec3 p;
  ASSERT_EQ(core::deltaForward(session_.model(), core::Vec3::Zero(), p), core::KinStatus::Ok);
  EXPECT_NEAR(model_->viewModel().pose().platform.z(), p.z(), 1e-12);
  // Closed form at theta = 0: z = sqrt(L^2 - (R + l - r)^2).
  EXPECT_NEAR(p.z(), std::sqrt(0.21 * 0.21 - 0.1505 * 0.1505), 1e-9);
}

}  // namespace
}  // namespace hapticon::ui
