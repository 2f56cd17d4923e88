// SPDX-License-Identifier: MIT
#pragma once
// The emergency stop from anywhere in the application (docs/console.md, "The emergency stop").
//
// Qt's shortcuts stop at a modal dialog: while one is open (a file dialog, a message box, a
// confirmation) the main window's actions, Qt::ApplicationShortcut ones included, never see a
// key, and the main window's red button cannot be clicked. So the e-stop does not rely on them:
//   - EmergencyStopGuard is an application-wide event filter. F12 triggers the e-stop action
//     whichever window, dialog, menu or widget has the keyboard focus; it also gives every dialog
//     the red e-stop button (addEmergencyStopButton) before it is first shown.
//   - It makes Qt's standard dialogs non-native (Qt::AA_DontUseNativeDialogs): a native file
//     dialog is another process's window, which neither sees the key nor can hold the button.
// The action is the one the main window's button and Device menu use, so every path stops the
// device the same way (torques to zero in the next cycle).
//
// Threads: GUI thread only.

#include <QObject>

class QAction;
class QDialog;
class QEvent;
class QToolButton;

namespace hapticon::ui {

class EmergencyStopGuard : public QObject {
  Q_OBJECT

 public:
  // The key that stops from anywhere.
  static constexpr Qt::Key kKey = Qt::Key_F12;
  // Installs itself on the application; triggers `estop` (which must outlive it, e.g. an action
  // of the window that is the parent).
  EmergencyStopGuard(QAction& estop, QObject* parent);
  ~EmergencyStopGuard() override;

  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  QAction& estop_;
};

// Adds the red e-stop button, triggering `estop`, at the bottom of `dialog` (object name
// "dialogEmergencyStopButton"); again if the dialog rebuilt its layout without it. Returns it.
QToolButton* addEmergencyStopButton(QDialog& dialog, QAction& estop);
// The red look of every e-stop button (the main window's and the dialogs').
void styleEmergencyStopButton(QToolButton& button);

}  // namespace hapticon::ui
