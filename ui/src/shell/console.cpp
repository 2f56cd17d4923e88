// SPDX-License-Identifier: MIT
#include "hapticon/ui/calibration/calibration_panel.hpp"
#include "hapticon/ui/shell/console.hpp"

#include <QApplication>
#include <QCommandLineParser>
#include <QJsonDocument>
#include <QMenu>
#include <QRegularExpression>
#include <QTimer>
#include <cstdio>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/ui/analysis/accuracy_panel.hpp"
#include "hapticon/ui/can/can_monitor_panel.hpp"
#include "hapticon/ui/shell/device_console.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/model/model_panel.hpp"
#include "hapticon/ui/shell/panel_busy.hpp"
#include "hapticon/ui/analysis/springs_panel.hpp"
#include "hapticon/ui/shell/style.hpp"
#include "hapticon/ui/streams/command_port_box.hpp"
#include "hapticon/ui/streams/dds_box.hpp"
#include "hapticon/ui/streams/streams_panel.hpp"
#include "hapticon/ui/tuning/tuning_panel.hpp"
#include "hapticon/ui/analysis/workspace_panel.hpp"
#include "hapticon/version.hpp"

namespace hapticon::ui {

namespace {

void printLine(std::FILE* stream, const QString& text) {
  std::fprintf(stream, "%s\n", text.toLocal8Bit().constData());
  std::fflush(stream);
}

}  // namespace

ParsedOptions parseConsoleOptions(const QStringList& arguments) {
  ParsedOptions parsed;
  QCommandLineParser parser;
  parser.setApplicationDescription(
      QStringLiteral("Hapticon: operator console for 7-DoF delta-based haptic devices."));
  const QCommandLineOption help_option(QStringList{QStringLiteral("h"), QStringLiteral("help")},
                                       QStringLiteral("Show this help and exit."));
  const QCommandLineOption version_option(QStringLiteral("version"),
                                          QStringLiteral("Show the version and exit."));
  const QCommandLineOption device_option(
      QStringLiteral("device"),
      QStringLiteral("Device description file (default: the reference device)."),
      QStringLiteral("FILE"));
  const QCommandLineOption shot_option(
      QStringLiteral("screenshot"),
      QStringLiteral("Render the window to a PNG file, then exit (works offscreen)."),
      QStringLiteral("FILE.png"));
  const QCommandLineOption tab_option(QStringLiteral("tab"),
                                      QStringLiteral("Show the panel with this id first."),
                                      QStringLiteral("ID"));
  const QCommandLineOption after_option(
      QStringLiteral("after-ms"),
      QStringLiteral("Milliseconds of running event loop before the screenshot (default 300)."),
      QStringLiteral("N"), QStringLiteral("300"));
  const QCommandLineOption connect_option(
      QStringLiteral("connect"),
      QStringLiteral("Connect to a device backend at start: sim, canopen, or replay:FILE.csv "
                     "(play a recording)."),
      QStringLiteral("BACKEND"));
  const QCommandLineOption can_option(
      QStringLiteral("can"),
      QStringLiteral("Endpoints of --connect canopen, one per bus of the description's CAN "
                     "mapping: SocketCAN interfaces or unix:PATH (hapticon-devsim --listen)."),
      QStringLiteral("E0,E1"));
  const QCommandLineOption can_lockstep_option(
      QStringLiteral("can-lockstep"),
      QStringLiteral("--connect canopen in lock-step with hapticon-devsim --lockstep."));
  const QCommandLineOption size_option(QStringLiteral("size"),
                                       QStringLiteral("Window size in pixels (default 1600x1000)."),
                                       QStringLiteral("WxH"), QStringLiteral("1600x1000"));
  const QCommandLineOption rate_option(
      QStringLiteral("rate"), QStringLiteral("Control rate of --connect [Hz]: 1000, 2000 or 4000."),
      QStringLiteral("HZ"), QStringLiteral("1000"));
  QStringList scenario_names;
  for (const std::string& n : core::scenarioNames())
    scenario_names << QString::fromStdString(n);
  const QCommandLineOption scenario_option(
      QStringLiteral("scenario"),
      QStringLiteral("Simulated world of --connect sim: %1 (default operator).")
          .arg(scenario_names.join(QStringLiteral(", "))),
      QStringLiteral("NAME"), QStringLiteral("operator"));
  const QCommandLineOption stats_option(
      QStringLiteral("stats-after-ms"),
      QStringLiteral("After N ms, print the run's counters as JSON (GUI-thread CPU time, engine "
                     "deadline misses, plot frames) and exit."),
      QStringLiteral("N"));
  const QCommandLineOption stats_from_option(
      QStringLiteral("stats-from-ms"),
      QStringLiteral("Start the counters of --stats-after-ms N ms after the start (default 0), "
                     "e.g. once the plots' history is full."),
      QStringLiteral("N"), QStringLiteral("0"));
  const QCommandLineOption compare_option(
      QStringLiteral("compare"),
      QStringLiteral("Start this comparison estimator after --connect, as the Tuning tab's "
                     "check box does (e.g. ekf)."),
      QStringLiteral("NAME"));
  const QCommandLineOption stream_option(
      QStringLiteral("stream"),
      QStringLiteral("Add a stream of the device's state to the Streams tab, e.g. "
                     "json:127.0.0.1:9870 (repeatable; loopback only, docs/streams.md)."),
      QStringLiteral("SPEC"));
  const QCommandLineOption command_option(
      QStringLiteral("command"),
      QStringLiteral("Listen for external wrench commands on the Streams tab's command port, "
                     "e.g. json:127.0.0.1:9880 (loopback only, docs/streams.md)."),
      QStringLiteral("SPEC"));
  const QCommandLineOption dds_option(
      QStringLiteral("dds"),
      QStringLiteral("Publish the device's state on DDS (ROS 2 topics) from the Streams tab's DDS "
                     "group: domain 0, loopback only, 1000 Hz (docs/dds.md)."));
  parser.addOptions({help_option, version_option, device_option, shot_option, tab_option,
                     after_option, connect_option, size_option, rate_option, scenario_option,
                     stats_option, stats_from_option, compare_option, can_option,
                     can_lockstep_option, stream_option, command_option, dds_option});

  auto fail = [&](const QString& message) {
    parsed.action = ParsedOptions::Action::Error;
    parsed.message = message;
    return parsed;
  };
  if (!parser.parse(arguments)) return fail(parser.errorText());
  if (!parser.positionalArguments().isEmpty()) {
    return fail(QStringLiteral("unexpected argument '%1' (options start with --; see --help)")
                    .arg(parser.positionalArguments().first()));
  }
  if (parser.isSet(help_option)) {
    parsed.action = ParsedOptions::Action::Help;
    parsed.message = parser.helpText();
    return parsed;
  }
  if (parser.isSet(version_option)) {
    parsed.action = ParsedOptions::Action::Version;
    parsed.message = QStringLiteral("hapticon ") + QLatin1String(kVersionLine);
    return parsed;
  }
  ConsoleOptions& o = parsed.options;
  o.device = parser.value(device_option);
  if (parser.isSet(device_option) && o.device.isEmpty()) {
    return fail(QStringLiteral("--device: expected a file name, got an empty string"));
  }
  o.screenshot = parser.value(shot_option);
  if (parser.isSet(shot_option) && o.screenshot.isEmpty()) {
    return fail(QStringLiteral("--screenshot: expected a file name, got an empty string"));
  }
  o.tab = parser.value(tab_option);
  o.streams = parser.values(stream_option);
  o.command = parser.value(command_option);
  if (parser.isSet(command_option) && o.command.isEmpty()) {
    return fail(QStringLiteral("--command: expected FORMAT:HOST:PORT, got an empty string"));
  }
  o.dds = parser.isSet(dds_option);
  bool ok = false;
  const QString after = parser.value(after_option);
  o.after_ms = after.toInt(&ok);
  if (!ok || o.after_ms < 0 || o.after_ms > 600000) {
    return fail(QStringLiteral("--after-ms: expected a whole number of milliseconds in "
                               "0..600000, got '%1'")
                    .arg(after));
  }
  o.connect = parser.value(connect_option);
  if (parser.isSet(connect_option) && o.connect != QStringLiteral("sim") &&
      o.connect != QStringLiteral("canopen") && !o.connect.startsWith(QStringLiteral("replay:"))) {
    return fail(
        QStringLiteral("--connect: unknown backend '%1' (known: sim, canopen, replay:FILE.csv)")
            .arg(o.connect));
  }
  if (o.connect == QStringLiteral("replay:")) {
    return fail(QStringLiteral("--connect replay:FILE.csv: expected a recording after 'replay:'"));
  }
  if (parser.isSet(can_option)) {
    o.can = parser.value(can_option).split(QLatin1Char(','), Qt::SkipEmptyParts);
    if (o.can.isEmpty()) return fail(QStringLiteral("--can: expected E0[,E1...], got nothing"));
  }
  o.can_lockstep = parser.isSet(can_lockstep_option);
  if ((parser.isSet(can_option) || o.can_lockstep) && o.connect != QStringLiteral("canopen")) {
    return fail(QStringLiteral("--can and --can-lockstep need --connect canopen"));
  }
  const QString rate = parser.value(rate_option);
  o.rate_hz = rate.toDouble(&ok);
  if (!ok || (o.rate_hz != 1000.0 && o.rate_hz != 2000.0 && o.rate_hz != 4000.0)) {
    return fail(QStringLiteral("--rate: expected 1000, 2000 or 4000 [Hz], got '%1'").arg(rate));
  }
  o.scenario = parser.value(scenario_option);
  if (!scenario_names.contains(o.scenario)) {
    return fail(QStringLiteral("--scenario: unknown scenario '%1' (known: %2)")
                    .arg(o.scenario, scenario_names.join(QStringLiteral(", "))));
  }
  if (parser.isSet(stats_option)) {
    const QString stats = parser.value(stats_option);
    o.stats_after_ms = stats.toInt(&ok);
    if (!ok || o.stats_after_ms < 0 || o.stats_after_ms > 3600000) {
      return fail(QStringLiteral("--stats-after-ms: expected a whole number of milliseconds in "
                                 "0..3600000, got '%1'")
                      .arg(stats));
    }
  }
  const QString stats_from = parser.value(stats_from_option);
  o.stats_from_ms = stats_from.toInt(&ok);
  if (!ok || o.stats_from_ms < 0 || o.stats_from_ms > 3600000) {
    return fail(QStringLiteral("--stats-from-ms: expected a whole number of milliseconds in "
                               "0..3600000, got '%1'")
                    .arg(stats_from));
  }
  if (parser.isSet(stats_from_option) &&
      (o.stats_after_ms < 0 || o.stats_from_ms >= o.stats_after_ms)) {
    return fail(QStringLiteral("--stats-from-ms: needs --stats-after-ms larger than it"));
  }
  o.compare = parser.value(compare_option);
  if (parser.isSet(compare_option)) {
    QStringList names;
    for (const std::string& n : core::estimatorNames())
      names << QString::fromStdString(n);
    if (!names.contains(o.compare)) {
      return fail(QStringLiteral("--compare: unknown estimator '%1' (known: %2)")
                      .arg(o.compare, names.join(QStringLiteral(", "))));
    }
    if (o.connect.isEmpty()) return fail(QStringLiteral("--compare needs --connect"));
  }
  const QString size = parser.value(size_option);
  static const QRegularExpression size_pattern(QStringLiteral("^(\\d{2,5})x(\\d{2,5})$"));
  const QRegularExpressionMatch match = size_pattern.match(size);
  const int w = match.hasMatch() ? match.captured(1).toInt() : 0;
  const int h = match.hasMatch() ? match.captured(2).toInt() : 0;
  if (w < 320 || h < 240 || w > 10000 || h > 10000) {
    return fail(QStringLiteral("--size: expected WIDTHxHEIGHT in pixels, from 320x240 to "
                               "10000x10000, got '%1'")
                    .arg(size));
  }
  o.size = QSize(w, h);
  return parsed;
}

void addStandardPanels(MainWindow& window, DeviceSession& session) {
  auto* model = new ModelPanel(session);
  window.addPanel(QString::fromLatin1(ModelPanel::kId), QStringLiteral("Model"), model);
  QAction* home = window.toolsMenu()->addAction(QStringLiteral("Model: joints to &home"), model,
                                                &ModelPanel::home);
  home->setShortcut(QKeySequence(QStringLiteral("Ctrl+H")));
  window.addPanel(QString::fromLatin1(WorkspacePanel::kId), QStringLiteral("Workspace"),
                  new WorkspacePanel(session));
  window.addPanel(QString::fromLatin1(AccuracyPanel::kId), QStringLiteral("Accuracy"),
                  new AccuracyPanel(session));
  window.addPanel(QString::fromLatin1(SpringsPanel::kId), QStringLiteral("Springs"),
                  new SpringsPanel(session));
  EngineController& controller = addDeviceConsole(window, session);
  addCanMonitor(window, controller);
  addTuningPanel(window, controller);
  addCalibrationPanel(window, session, controller);
  addStreamsPanel(window, controller);
}

int runConsole(QApplication& app, const QStringList& arguments) {
  const ParsedOptions parsed = parseConsoleOptions(arguments);
  switch (parsed.action) {
    case ParsedOptions::Action::Help:
    case ParsedOptions::Action::Version:
      printLine(stdout, parsed.message);
      return 0;
    case ParsedOptions::Action::Error:
      printLine(stderr, QStringLiteral("hapticon: ") + parsed.message);
      return 2;
    case ParsedOptions::Action::Run:
      break;
  }
  const ConsoleOptions& o = parsed.options;
  QApplication::setApplicationVersion(QLatin1String(kVersion));
  const std::string device_path =
      o.device.isEmpty() ? core::referenceDevicePath() : o.device.toStdString();
  LoadResult loaded = loadDeviceDescription(device_path);
  if (!loaded.ok()) {
    printLine(stderr,
              QStringLiteral("hapticon: --device: ") + QString::fromStdString(loaded.error));
    return 2;
  }

  applyConsoleStyle(app);
  DeviceSession session(std::move(*loaded.model));
  MainWindow window(session);
  addStandardPanels(window, session);
  if (!o.tab.isEmpty() && !window.showPanel(o.tab)) {
    printLine(stderr, QStringLiteral("hapticon: --tab: unknown panel '%1' (known: %2)")
                          .arg(o.tab, window.panelIds().join(QStringLiteral(", "))));
    return 2;
  }
  for (const QString& spec : o.streams) {
    auto* streams =
        qobject_cast<StreamsPanel*>(window.panel(QString::fromLatin1(StreamsPanel::kId)));
    const QString error = streams == nullptr ? QStringLiteral("the Streams panel is missing")
                                             : streams->addSpec(spec);
    if (!error.isEmpty()) {
      printLine(stderr, QStringLiteral("hapticon: --stream: ") + error);
      return 2;
    }
  }
  if (!o.command.isEmpty()) {
    auto* streams =
        qobject_cast<StreamsPanel*>(window.panel(QString::fromLatin1(StreamsPanel::kId)));
    const QString error = streams == nullptr ? QStringLiteral("the Streams panel is missing")
                                             : streams->commandPort()->listenSpec(o.command);
    if (!error.isEmpty()) {
      printLine(stderr, QStringLiteral("hapticon: --command: ") + error);
      return 2;
    }
  }
  if (o.dds) {
    auto* streams =
        qobject_cast<StreamsPanel*>(window.panel(QString::fromLatin1(StreamsPanel::kId)));
    const QString error = streams == nullptr || streams->dds() == nullptr
                              ? QStringLiteral("the Streams panel is missing")
                              : streams->dds()->setPublishing(true);
    if (!error.isEmpty()) {
      printLine(stderr, QStringLiteral("hapticon: --dds: ") + error);
      return 2;
    }
  }
  if (!o.connect.isEmpty()) {
    const QString error =
        o.connect == QStringLiteral("canopen")
            ? connectCanopenFromCommandLine(window, o.can, o.rate_hz, o.can_lockstep)
            : connectFromCommandLine(window, o.connect, o.rate_hz, o.scenario);
    if (!error.isEmpty()) {
      printLine(stderr, QStringLiteral("hapticon: --connect %1: ").arg(o.connect) + error);
      return 2;
    }
    if (!o.compare.isEmpty()) {
      auto* tuning =
          qobject_cast<TuningPanel*>(window.panel(QString::fromLatin1(TuningPanel::kId)));
      const QString compare_error =
          tuning == nullptr ? QStringLiteral("the Tuning panel is missing")
                            : tuning->session().setComparison(o.compare.toStdString(), true);
      if (!compare_error.isEmpty()) {
        printLine(stderr,
                  QStringLiteral("hapticon: --compare %1: ").arg(o.compare) + compare_error);
        return 2;
      }
    }
    if (o.tab.isEmpty()) window.showPanel(QStringLiteral("plots"));
  }
  window.resize(o.size);
  window.show();
  if (window.size() != o.size) {
    printLine(stderr, QStringLiteral("hapticon: --size %1x%2 is below the window's minimum; using "
                                     "%3x%4")
                          .arg(o.size.width())
                          .arg(o.size.height())
                          .arg(window.width())
                          .arg(window.height()));
  }
  if (o.screenshot.isEmpty() && o.stats_after_ms < 0) return app.exec();

  int status = 0;
  if (!o.screenshot.isEmpty()) {
    // Panels still computing their picture (an analysis started when shown) are waited for.
    QTimer::singleShot(o.after_ms, &window, [&] {
      whenPanelsIdle(window, 180000, [&](bool late) {
        if (late) {
          printLine(stderr, QStringLiteral("hapticon: --screenshot: still busy after 180 s: ") +
                                busyPanels(window).join(QStringLiteral(", ")));
        }
        const QString error = window.saveScreenshot(o.screenshot);
        if (!error.isEmpty()) {
          printLine(stderr, QStringLiteral("hapticon: --screenshot: ") + error);
          status = 1;
        }
        if (o.stats_after_ms < 0) app.exit(status);
      });
    });
  }
  ConsoleStats stats(window);
  if (o.stats_after_ms >= 0 && o.stats_from_ms > 0)
    QTimer::singleShot(o.stats_from_ms, &window, [&] { stats.start(); });
  if (o.stats_after_ms >= 0) {
    QTimer::singleShot(o.stats_after_ms, &window, [&] {
      printLine(stdout,
                QString::fromUtf8(QJsonDocument(stats.report()).toJson(QJsonDocument::Compact)));
      app.exit(status);
    });
  }
  app.exec();
  return status;
}

}  // namespace hapticon::ui
