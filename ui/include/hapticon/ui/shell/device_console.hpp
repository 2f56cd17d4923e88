// SPDX-License-Identifier: MIT
#pragma once
// The device side of the console, added to a MainWindow by addStandardPanels(): the
// EngineController (a child of the window), the Device and Live plots panels, the Device menu
// and tool bar actions wired to it (Connect, Disconnect, Enable force, Emergency stop, Start /
// Stop recording), an always-visible Emergency stop button at the right of the tool bar (also
// Esc and F12), and the status-bar fields (device state, loop rate achieved, p99 jitter, missed
// deadlines, recording).
//
// Threads: GUI thread only.

#include <QJsonObject>
#include <QString>

namespace hapticon::ui {

class DeviceSession;
class EngineController;
class MainWindow;
struct ConsoleOptions;

// Adds the device panels and wiring; returns the window's controller.
EngineController& addDeviceConsole(MainWindow& window, DeviceSession& session);
// The controller addDeviceConsole() made for this window, or nullptr.
EngineController* findEngineController(const MainWindow& window);

// Connects the simulator from the command line (--connect sim, --rate, --scenario), through
// the Device panel's form so the panel shows the settings used. Returns an empty string or
// the error.
QString connectFromCommandLine(MainWindow& window, const QString& backend, double rate_hz,
                               const QString& scenario);

// The console's own counters for the performance figure: CPU time of the calling (GUI)
// thread [s] (CLOCK_THREAD_CPUTIME_ID).
double guiThreadCpuSeconds();

// A snapshot of the counters at the start of a measured run and the JSON of the run.
class ConsoleStats {
 public:
  explicit ConsoleStats(MainWindow& window);
  // Starts (or restarts) the measurement now.
  void start();
  // {"duration_s", "ui_thread_cpu_s", "ui_cpu_fraction", "plots_visible", "plot_frames",
  //  "plot_painted_frames", "plot_view", "plot_comparison", "plot_window_s", "plot_joint",
  //  "plot_points_per_frame", "telemetry": {...}, "engine": {...}} over the run.
  QJsonObject report() const;

 private:
  MainWindow& window_;
  double cpu0_ = 0.0;
  qint64 wall0_ns_ = 0;
  quint64 cycles0_ = 0;
  quint64 missed0_ = 0;
  quint64 frames0_ = 0;
  quint64 painted0_ = 0;
  quint64 drains0_ = 0;
  quint64 received0_ = 0;
  quint64 dropped0_ = 0;
};

}  // namespace hapticon::ui
