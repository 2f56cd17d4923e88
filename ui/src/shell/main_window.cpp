// SPDX-License-Identifier: MIT
#include "hapticon/ui/shell/main_window.hpp"

#include <QAction>
#include <QApplication>
#include <QFileDialog>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QPixmap>
#include <QStatusBar>
#include <QStyle>
#include <QTabWidget>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/emergency_stop.hpp"

namespace hapticon::ui {

MainWindow::MainWindow(DeviceSession& session, QWidget* parent)
    : QMainWindow(parent), session_(session), device_state_(QStringLiteral("disconnected")) {
  setWindowTitle(QStringLiteral("Hapticon \u2014 haptic device console"));
  tabs_ = new QTabWidget;
  tabs_->setDocumentMode(true);
  tabs_->setObjectName(QStringLiteral("panels"));
  buildMenus();
  buildCommandStrip();

  file_status_ = new QLabel;
  file_status_->setObjectName(QStringLiteral("statusDeviceFile"));
  state_status_ = new QLabel;
  state_status_->setObjectName(QStringLiteral("statusDeviceState"));
  statusBar()->addWidget(file_status_, 1);
  statusBar()->addPermanentWidget(state_status_);
  connect(&session_, &DeviceSession::modelChanged, this, &MainWindow::refreshStatus);
  refreshStatus();
}

void MainWindow::buildMenus() {
  QStyle* st = style();
  QMenu* file = menuBar()->addMenu(QStringLiteral("&File"));
  QAction* open = file->addAction(st->standardIcon(QStyle::SP_DialogOpenButton),
                                  QStringLiteral("&Open device description\u2026"), this,
                                  &MainWindow::chooseDeviceFile);
  open->setShortcut(QKeySequence::Open);
  open->setObjectName(QStringLiteral("actionOpenDevice"));
  open->setIconText(QStringLiteral("Open device\u2026"));  // the tool bar's shorter label
  QAction* shot = file->addAction(st->standardIcon(QStyle::SP_DialogSaveButton),
                                  QStringLiteral("Save &screenshot\u2026"), this,
                                  &MainWindow::chooseScreenshotFile);
  shot->setObjectName(QStringLiteral("actionScreenshot"));
  shot->setIconText(QStringLiteral("Screenshot\u2026"));
  file->addSeparator();
  QAction* quit = file->addAction(QStringLiteral("&Quit"), this, &QWidget::close);
  quit->setShortcut(QKeySequence::Quit);

  view_menu_ = menuBar()->addMenu(QStringLiteral("&View"));

  QMenu* device = menuBar()->addMenu(QStringLiteral("&Device"));
  const QString later = QStringLiteral("Available once the real-time engine is wired in");
  auto deviceAction = [&](QStyle::StandardPixmap icon, const QString& text, const char* name) {
    QAction* a = device->addAction(st->standardIcon(icon), text);
    a->setObjectName(QString::fromLatin1(name));
    a->setEnabled(false);
    a->setStatusTip(later);
    a->setToolTip(text + QStringLiteral(" \u2014 ") + later);
    return a;
  };
  connect_action_ = deviceAction(QStyle::SP_MediaPlay, QStringLiteral("&Connect"), "actionConnect");
  disconnect_action_ =
      deviceAction(QStyle::SP_MediaStop, QStringLiteral("&Disconnect"), "actionDisconnect");
  device->addSeparator();
  enable_force_action_ = deviceAction(QStyle::SP_MediaSeekForward, QStringLiteral("&Enable force"),
                                      "actionEnableForce");
  estop_action_ = deviceAction(QStyle::SP_BrowserStop, QStringLiteral("Emergency &stop"),
                               "actionEmergencyStop");
  estop_action_->setShortcut(QKeySequence(Qt::Key_Escape));

  tools_menu_ = menuBar()->addMenu(QStringLiteral("&Tools"));
  tools_menu_->setObjectName(QStringLiteral("menuTools"));

  QMenu* help = menuBar()->addMenu(QStringLiteral("&Help"));
  help->addAction(QStringLiteral("&About Hapticon"), this, &MainWindow::showAbout);
  help->addAction(QStringLiteral("About &Qt"), qApp, &QApplication::aboutQt);

  tool_bar_ = new QToolBar(QStringLiteral("Main"));
  tool_bar_->setObjectName(QStringLiteral("mainToolBar"));
  tool_bar_->setMovable(false);
  tool_bar_->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  tool_bar_->addAction(open);
  tool_bar_->addAction(shot);
  tool_bar_->addSeparator();
  tool_bar_->addAction(connect_action_);
  tool_bar_->addAction(disconnect_action_);
  tool_bar_->addAction(enable_force_action_);

  // Not a tool-bar item: a narrow window pushes the tool bar's last items into its » menu.
  estop_button_ = new QToolButton;
  estop_button_->setObjectName(QStringLiteral("emergencyStopButton"));
  estop_button_->setDefaultAction(estop_action_);
  styleEmergencyStopButton(*estop_button_);
}

void MainWindow::buildCommandStrip() {
  // The strip above the tabs: the tool bar takes what is left beside the emergency stop, so the
  // stop keeps its place and its size at any window width (the tool bar overflows instead).
  auto* strip = new QWidget;
  strip->setObjectName(QStringLiteral("commandStrip"));
  auto* row = new QHBoxLayout(strip);
  row->setContentsMargins(0, 2, 6, 2);
  row->setSpacing(6);
  row->addWidget(tool_bar_, 1);
  row->addWidget(estop_button_, 0, Qt::AlignVCenter);

  auto* body = new QWidget;
  body->setObjectName(QStringLiteral("consoleBody"));
  auto* column = new QVBoxLayout(body);
  column->setContentsMargins(0, 0, 0, 0);
  column->setSpacing(0);
  column->addWidget(strip);
  column->addWidget(tabs_, 1);
  setCentralWidget(body);
}

bool MainWindow::addPanel(const QString& id, const QString& title, QWidget* panel) {
  if (id.isEmpty() || panel == nullptr || this->panel(id) != nullptr) return false;
  panel->setObjectName(id + QStringLiteral("Panel"));
  tabs_->addTab(panel, title);
  QAction* action = view_menu_->addAction(title, this, [this, id] { showPanel(id); });
  const int number = int(panels_.size()) + 1;
  if (number <= 9) action->setShortcut(QKeySequence(QStringLiteral("Ctrl+%1").arg(number)));
  panels_.push_back({id, panel, action});
  return true;
}

bool MainWindow::showPanel(const QString& id) {
  QWidget* w = panel(id);
  if (w == nullptr) return false;
  tabs_->setCurrentWidget(w);
  return true;
}

QStringList MainWindow::panelIds() const {
  QStringList ids;
  for (const PanelEntry& e : panels_)
    ids << e.id;
  return ids;
}

QString MainWindow::currentPanelId() const {
  for (const PanelEntry& e : panels_) {
    if (e.widget == tabs_->currentWidget()) return e.id;
  }
  return {};
}

QWidget* MainWindow::panel(const QString& id) const {
  for (const PanelEntry& e : panels_) {
    if (e.id == id) return e.widget;
  }
  return nullptr;
}

bool MainWindow::openDeviceDescription(const QString& path) {
  const QString error = session_.load(path);
  if (error.isEmpty()) return true;  // the status bar's file label follows modelChanged()
  auto* box =
      new QMessageBox(QMessageBox::Critical, QStringLiteral("Cannot load device description"),
                      QStringLiteral("The device description could not be loaded; the "
                                     "previous device stays active."),
                      QMessageBox::Ok, this);
  box->setObjectName(QStringLiteral("loadErrorBox"));
  box->setInformativeText(error);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
  emit loadFailed(error);
  return false;
}

QString MainWindow::saveScreenshot(const QString& path) {
  const QPixmap pixmap = grab();
  if (pixmap.isNull()) return QStringLiteral("the window could not be rendered");
  if (!pixmap.save(path, "PNG")) return QStringLiteral("cannot write PNG file ") + path;
  return {};
}

void MainWindow::setDeviceState(const QString& state) {
  device_state_ = state;
  refreshStatus();
}

void MainWindow::refreshStatus() {
  file_status_->setText(QStringLiteral("Device: ") + session_.sourceText());
  state_status_->setText(QStringLiteral("State: ") + device_state_);
}

void MainWindow::chooseDeviceFile() {
  const QString path =
      QFileDialog::getOpenFileName(this, QStringLiteral("Open device description"), QString(),
                                   QStringLiteral("Device descriptions (*.json);;All files (*)"));
  if (!path.isEmpty()) openDeviceDescription(path);
}

void MainWindow::chooseScreenshotFile() {
  const QString path = QFileDialog::getSaveFileName(this, QStringLiteral("Save screenshot"),
                                                    QStringLiteral("hapticon.png"),
                                                    QStringLiteral("PNG images (*.png)"));
  if (path.isEmpty()) return;
  const QString error = saveScreenshot(path);
  if (!error.isEmpty()) {
    QMessageBox::warning(this, QStringLiteral("Screenshot not saved"), error);
  } else {
    statusBar()->showMessage(QStringLiteral("Saved ") + path, 5000);
  }
}

void MainWindow::showAbout() {
  QMessageBox::about(
      this, QStringLiteral("About Hapticon"),
      QStringLiteral("<b>Hapticon %1</b><p>Operator console for 7-DoF delta-based haptic "
                     "devices: device model, kinematics and dynamics, live estimation and "
                     "analysis.</p><p>Units: the console shows mm and degrees; files and "
                     "computations use SI units.</p>")
          .arg(QApplication::applicationVersion()));
}

}  // namespace hapticon::ui
