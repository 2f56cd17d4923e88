// SPDX-License-Identifier: MIT
#pragma once
// The console application: command-line options, the standard panels, and the run loop that
// app/hapticon/main.cpp calls. Exit status: 0 on success, 2 on a bad option or a device file
// that does not load (one line on stderr), 1 when a screenshot cannot be written.
//
// Threads: GUI thread only.

#include <QSize>
#include <QString>
#include <QStringList>

class QApplication;

namespace hapticon::ui {

class DeviceSession;
class MainWindow;

struct ConsoleOptions {
  QString device;             // --device FILE; empty = the reference device
  QString screenshot;         // --screenshot FILE.png; empty = run interactively
  QString tab;                // --tab ID; empty = the first panel
  int after_ms = 300;         // --after-ms N: event-loop time before the screenshot [ms]
  QString connect;            // --connect BACKEND ("sim" or "canopen")
  QStringList can;            // --can E0,E1,...: endpoints of --connect canopen, one per bus
  bool can_lockstep = false;  // --can-lockstep: the emulator runs with --lockstep
  double rate_hz = 1000.0;    // --rate HZ: control rate of --connect (1000, 2000 or 4000)
  QString scenario = QStringLiteral("operator");  // --scenario NAME of --connect sim
  int stats_after_ms = -1;  // --stats-after-ms N: print the run's counters as JSON, then exit
  int stats_from_ms = 0;    // --stats-from-ms N: the counters start N ms after the start
  QString compare;          // --compare NAME: a comparison estimator started after --connect
  QSize size{1600, 1000};   // --size WxH [px]
  QStringList streams;      // --stream SPEC (repeatable): Streams tab entries, loopback only
  QString command;          // --command SPEC: the Streams tab's command port, loopback only
  bool dds = false;         // --dds: the Streams tab's DDS group publishes the state
};

struct ParsedOptions {
  enum class Action { Run, Help, Version, Error };
  Action action = Action::Run;
  ConsoleOptions options;
  QString message;  // help text, version text, or the error (one line)
};

// Parses the command line (arguments[0] is the program). Never exits the process.
ParsedOptions parseConsoleOptions(const QStringList& arguments);

// Adds the standard panels (today: Model) to the window; later issues add theirs here.
void addStandardPanels(MainWindow& window, DeviceSession& session);

// Runs the console with `arguments` in the existing QApplication; returns the exit status.
int runConsole(QApplication& app, const QStringList& arguments);

}  // namespace hapticon::ui
