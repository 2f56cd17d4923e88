// SPDX-License-Identifier: MIT
#include "hapticon/ui/shell/device_console.hpp"

#include <QAction>
#include <QComboBox>
#include <QDir>
#include <QFileDialog>
#include <QLabel>
#include <QMenu>
#include <QMessageBox>
#include <QStatusBar>
#include <QStyle>
#include <QToolBar>
#include <ctime>

#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/device/loop_timing_view.hpp"
#include "hapticon/ui/device/replay_settings_form.hpp"
#include "hapticon/ui/haptics/haptics_panel.hpp"
#include "hapticon/ui/plots/live_plots_panel.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/emergency_stop.hpp"
#include "hapticon/ui/shell/main_window.hpp"

namespace hapticon::ui {

namespace {

constexpr const char* kControllerName = "engineController";

QString statusLine(const EngineController& c) {
  const ControllerStatus& s = c.status();
  if (c.engine() == nullptr) return QStringLiteral("Loop: not running  |  Recording: off");
  QString rec =
      s.recording ? QStringLiteral("<b style='color:#c0171d'>REC</b> %1 rows").arg(s.recording_rows)
                  : QStringLiteral("Recording: off");
  QString commands;
  if (s.external_accepted > 0) {
    commands = QStringLiteral("  |  commands %1%2, timeouts %3")
                   .arg(s.external_accepted)
                   .arg(s.external_active ? QStringLiteral(" (holding one)") : QString())
                   .arg(s.external_timeouts);
  }
  const QString rate = loopRateLow(s, c.settings().mode == EngineMode::RealTime)
                           ? QStringLiteral("<b style='color:#c0171d'>%1 Hz of %2 (low)</b>")
                                 .arg(s.achieved_rate_hz, 0, 'f', 1)
                                 .arg(s.rate_hz, 0, 'f', 0)
                           : QStringLiteral("%1 Hz").arg(s.achieved_rate_hz, 0, 'f', 1);
  return QStringLiteral("Loop: %1  |  jitter p99 %2 \u00b5s  |  missed %3, skipped %4%5  |  %6")
      .arg(rate)
      .arg(s.jitter_p99_us, 0, 'f', 0)
      .arg(s.missed_deadlines)
      .arg(s.skipped_periods)
      .arg(commands, rec);
}

}  // namespace

double guiThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

EngineController* findEngineController(const MainWindow& window) {
  return window.findChild<EngineController*>(QString::fromLatin1(kControllerName),
                                             Qt::FindDirectChildrenOnly);
}

EngineController& addDeviceConsole(MainWindow& window, DeviceSession& session) {
  auto* controller = new EngineController(session, &window);
  controller->setObjectName(QString::fromLatin1(kControllerName));
  auto* device = new DevicePanel(*controller);
  window.addPanel(QString::fromLatin1(DevicePanel::kId), QStringLiteral("Device"), device);
  auto* plots = new LivePlotsPanel(*controller);
  window.addPanel(QString::fromLatin1(LivePlotsPanel::kId), QStringLiteral("Live plots"), plots);
  addHapticsPanel(window, *controller);

  // Device actions.
  QAction* connect_action = window.connectAction();
  QAction* disconnect_action = window.disconnectAction();
  QAction* force_action = window.enableForceAction();
  QAction* estop = window.emergencyStopAction();
  for (QAction* a : {connect_action, disconnect_action, force_action, estop}) {
    a->setStatusTip(QString());
  }
  connect_action->setToolTip(QStringLiteral("Connect the backend chosen in the Device panel"));
  disconnect_action->setToolTip(QStringLiteral("Stop the loop and disconnect the device"));
  force_action->setCheckable(true);
  force_action->setToolTip(QStringLiteral("Enable or disable force output to the motors"));
  estop->setShortcuts({QKeySequence(Qt::Key_Escape), QKeySequence(Qt::Key_F12)});
  estop->setShortcutContext(Qt::ApplicationShortcut);
  estop->setText(QStringLiteral("EMERGENCY STOP  (F12)"));
  estop->setToolTip(QStringLiteral(
      "Emergency stop: torques to zero in the next cycle, device to fault (F12 from anywhere, "
      "dialogs included; Esc in the main window)"));
  estop->setEnabled(true);
  // F12 and a red button in every dialog: Qt's shortcuts stop at a modal dialog.
  new EmergencyStopGuard(*estop, &window);
  QObject::connect(connect_action, &QAction::triggered, device,
                   [device] { device->connectSelected(); });
  QObject::connect(disconnect_action, &QAction::triggered, device, &DevicePanel::disconnectDevice);
  QObject::connect(force_action, &QAction::triggered, device,
                   [device](bool on) { device->setForce(on); });
  QObject::connect(estop, &QAction::triggered, controller,
                   [controller] { controller->emergencyStop(); });

  // Recording.
  // (The emergency stop's button is the main window's, beside the tool bar.)
  QToolBar* bar = window.mainToolBar();
  QStyle* st = window.style();
  bar->addSeparator();
  QAction* rec_start = bar->addAction(st->standardIcon(QStyle::SP_DialogSaveButton),
                                      QStringLiteral("Start recording\u2026"));
  rec_start->setObjectName(QStringLiteral("actionStartRecording"));
  rec_start->setToolTip(QStringLiteral("Record the telemetry to a CSV file (core Recorder)"));
  QAction* rec_stop =
      bar->addAction(st->standardIcon(QStyle::SP_MediaStop), QStringLiteral("Stop recording"));
  rec_stop->setObjectName(QStringLiteral("actionStopRecording"));
  MainWindow* win = &window;
  QObject::connect(rec_start, &QAction::triggered, controller, [controller, win] {
    const QString path = QFileDialog::getSaveFileName(
        win, QStringLiteral("Record telemetry"), QDir::current().filePath(defaultRecordingName()),
        QStringLiteral("CSV files (*.csv)"));
    if (path.isEmpty()) return;
    const QString error = controller->startRecording(path);
    if (!error.isEmpty()) QMessageBox::warning(win, QStringLiteral("Recording not started"), error);
  });
  QObject::connect(rec_stop, &QAction::triggered, controller,
                   [controller] { controller->stopRecording(); });

  // Status bar.
  auto* loop_label = new QLabel;
  loop_label->setObjectName(QStringLiteral("statusLoop"));
  loop_label->setTextFormat(Qt::RichText);
  window.statusBar()->addPermanentWidget(loop_label);

  auto refresh = [controller, win, connect_action, disconnect_action, force_action, rec_start,
                  rec_stop, loop_label] {
    const ControllerStatus& s = controller->status();
    const bool connected = controller->engine() != nullptr;
    connect_action->setEnabled(!connected);
    disconnect_action->setEnabled(connected);
    const bool can_force = connected && controller->backend() != nullptr &&
                           controller->backend()->forceRefusal() == nullptr;  // not a replay
    force_action->setEnabled(
        connected && (s.force_enabled || (can_force && s.state == core::DeviceState::Enabled)));
    force_action->setChecked(s.force_enabled);
    force_action->setText(s.force_enabled ? QStringLiteral("Disable force")
                                          : QStringLiteral("Enable force"));
    rec_start->setEnabled(connected && !s.recording);
    rec_stop->setEnabled(s.recording);
    win->setDeviceState(connected && s.force_enabled
                            ? stateText(s.state) + QStringLiteral(", force on")
                            : stateText(s.state));
    loop_label->setText(statusLine(*controller));
  };
  QObject::connect(controller, &EngineController::statusChanged, win, refresh);
  QObject::connect(controller, &EngineController::engineChanged, win, refresh);
  refresh();
  return *controller;
}

QString connectFromCommandLine(MainWindow& window, const QString& backend, double rate_hz,
                               const QString& scenario) {
  auto* device = qobject_cast<DevicePanel*>(window.panel(QString::fromLatin1(DevicePanel::kId)));
  if (device == nullptr) return QStringLiteral("the Device panel is missing");
  if (backend.startsWith(QStringLiteral("replay:"))) {
    device->selectBackend(QStringLiteral("replay"));
    device->replayForm()->setInput(backend.mid(7));
    return device->connectSelected();
  }
  if (backend != QStringLiteral("sim")) return QStringLiteral("unknown backend '%1'").arg(backend);
  device->simForm()->setRate(rate_hz);
  if (!scenario.isEmpty()) device->simForm()->setScenario(scenario);
  return device->connectSelected();
}

ConsoleStats::ConsoleStats(MainWindow& window) : window_(window) {
  start();
}

void ConsoleStats::start() {
  cpu0_ = guiThreadCpuSeconds();
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  wall0_ns_ = qint64(ts.tv_sec) * 1000000000 + ts.tv_nsec;
  const EngineController* c = findEngineController(window_);
  cycles0_ = missed0_ = frames0_ = painted0_ = received0_ = dropped0_ = drains0_ = 0;
  if (c != nullptr) {
    if (c->engine() != nullptr) {
      const core::EngineStatus s = c->engine()->status();
      cycles0_ = s.cycles;
      missed0_ = s.missed_deadlines;
    }
    received0_ = c->status().telemetry_received;
    drains0_ = c->drains();
    dropped0_ = c->status().telemetry_dropped;
  }
  if (auto* p =
          qobject_cast<LivePlotsPanel*>(window_.panel(QString::fromLatin1(LivePlotsPanel::kId)))) {
    frames0_ = p->frames();
    painted0_ = p->paintedFrames();
  }
}

QJsonObject ConsoleStats::report() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const double wall = 1e-9 * double(qint64(ts.tv_sec) * 1000000000 + ts.tv_nsec - wall0_ns_);
  const double cpu = guiThreadCpuSeconds() - cpu0_;
  QJsonObject o;
  o[QStringLiteral("duration_s")] = wall;
  o[QStringLiteral("ui_thread_cpu_s")] = cpu;
  o[QStringLiteral("ui_cpu_fraction")] = wall > 0.0 ? cpu / wall : 0.0;
  o[QStringLiteral("current_panel")] = window_.currentPanelId();
  auto* plots =
      qobject_cast<LivePlotsPanel*>(window_.panel(QString::fromLatin1(LivePlotsPanel::kId)));
  o[QStringLiteral("plots_visible")] = plots != nullptr && plots->isVisible();
  if (plots != nullptr) {
    o[QStringLiteral("plot_frames")] = double(plots->frames() - frames0_);
    o[QStringLiteral("plot_painted_frames")] = double(plots->paintedFrames() - painted0_);
    o[QStringLiteral("plot_view")] = plots->viewBox()->currentText();
    o[QStringLiteral("plot_comparison")] = plots->comparisonBox()->currentText();
    o[QStringLiteral("plot_window_s")] = plots->model().window();
    o[QStringLiteral("plot_joint")] = plots->model().joint() < 0
                                          ? QStringLiteral("all")
                                          : QString::number(plots->model().joint() + 1);
    o[QStringLiteral("plot_points_per_frame")] = double(plots->model().shownPointCount());
  }
  const EngineController* c = findEngineController(window_);
  if (c != nullptr && c->engine() != nullptr) {
    const core::EngineStatus s = c->engine()->status();
    QJsonObject e;
    e[QStringLiteral("rate_hz")] = s.rate_hz;
    e[QStringLiteral("cycles")] = double(s.cycles - cycles0_);
    e[QStringLiteral("missed_deadlines")] = double(s.missed_deadlines - missed0_);
    e[QStringLiteral("missed_fraction")] =
        s.cycles > cycles0_ ? double(s.missed_deadlines - missed0_) / double(s.cycles - cycles0_)
                            : 0.0;
    e[QStringLiteral("period_jitter_p99_us")] = s.period_jitter_us.p99;
    e[QStringLiteral("compute_p99_us")] = s.compute_us.p99;
    e[QStringLiteral("scheduler")] = QString::fromStdString(s.scheduler);
    e[QStringLiteral("memory_locked")] = s.memory_locked;
    e[QStringLiteral("state")] = stateText(s.state);
    o[QStringLiteral("engine")] = e;
    QJsonObject t;
    t[QStringLiteral("received")] = double(c->status().telemetry_received - received0_);
    t[QStringLiteral("dropped")] = double(c->status().telemetry_dropped - dropped0_);
    t[QStringLiteral("drains")] = double(c->drains() - drains0_);
    o[QStringLiteral("telemetry")] = t;
  }
  return o;
}

}  // namespace hapticon::ui
