// SPDX-License-Identifier: MIT
#pragma once
// MainWindow: menus, a command strip (the tool bar and, at its right end, the emergency stop),
// status bar and a tab widget of panels. It knows no panel's internals: panels are added with
// addPanel() (see console.hpp, which registers the standard ones) and get a View menu entry
// each. Device actions exist from the start, disabled, for the engine issue to wire.
//
// The emergency stop button is not a tool-bar item: the strip lays it out beside the tool bar at
// its own size, so it stays visible at every window size, while the tool bar's last items go to
// its overflow menu (») when the window is narrow.
//
// Threads: GUI thread only.

#include <QMainWindow>
#include <QString>
#include <QStringList>
#include <vector>

class QAction;
class QLabel;
class QMenu;
class QTabWidget;
class QToolBar;
class QToolButton;

namespace hapticon::ui {

class DeviceSession;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(DeviceSession& session, QWidget* parent = nullptr);

  // Adds `panel` as a tab titled `title`, with a View menu entry; the window takes ownership.
  // `id` (e.g. "model") names it for showPanel() and --tab. Returns false (and does not take
  // the panel) if the id is empty or already used.
  bool addPanel(const QString& id, const QString& title, QWidget* panel);
  // Brings the panel to front. Returns false if no panel has that id.
  bool showPanel(const QString& id);
  QStringList panelIds() const;
  QString currentPanelId() const;
  QWidget* panel(const QString& id) const;

  // Loads a description as File → Open does, without the file dialog. On failure the error is
  // shown in a window-modal message box (opened, not exec'd, so callers never block) and
  // loadFailed() is emitted. Returns true on success.
  bool openDeviceDescription(const QString& path);
  // Renders the window to a PNG. Returns an empty string, or what went wrong.
  QString saveScreenshot(const QString& path);

  // Menus and actions later issues extend.
  QMenu* toolsMenu() const { return tools_menu_; }
  QToolBar* mainToolBar() const { return tool_bar_; }
  QAction* connectAction() const { return connect_action_; }
  QAction* disconnectAction() const { return disconnect_action_; }
  QAction* enableForceAction() const { return enable_force_action_; }
  QAction* emergencyStopAction() const { return estop_action_; }
  // The always-visible button of emergencyStopAction() (object name "emergencyStopButton").
  QToolButton* emergencyStopButton() const { return estop_button_; }
  // Device state shown in the status bar (e.g. "disconnected").
  void setDeviceState(const QString& state);

 signals:
  void loadFailed(const QString& message);

 private:
  void buildMenus();
  void buildCommandStrip();
  void refreshStatus();
  void chooseDeviceFile();
  void chooseScreenshotFile();
  void showAbout();

  struct PanelEntry {
    QString id;
    QWidget* widget;
    QAction* view_action;
  };

  DeviceSession& session_;
  QTabWidget* tabs_ = nullptr;
  std::vector<PanelEntry> panels_;
  QMenu* view_menu_ = nullptr;
  QMenu* tools_menu_ = nullptr;
  QToolBar* tool_bar_ = nullptr;
  QAction* connect_action_ = nullptr;
  QAction* disconnect_action_ = nullptr;
  QAction* enable_force_action_ = nullptr;
  QAction* estop_action_ = nullptr;
  QToolButton* estop_button_ = nullptr;
  QLabel* file_status_ = nullptr;
  QLabel* state_status_ = nullptr;
  QString device_state_;
};

}  // namespace hapticon::ui
