// SPDX-License-Identifier: MIT
#include "hapticon/ui/shell/emergency_stop.hpp"

#include <QAction>
#include <QApplication>
#include <QBoxLayout>
#include <QDialog>
#include <QEvent>
#include <QGridLayout>
#include <QKeyEvent>
#include <QToolButton>

namespace hapticon::ui {

namespace {

constexpr const char* kDialogButtonName = "dialogEmergencyStopButton";

bool isStopKey(const QEvent* event) {
  const auto* key = static_cast<const QKeyEvent*>(event);
  return key->key() == EmergencyStopGuard::kKey;
}

}  // namespace

EmergencyStopGuard::EmergencyStopGuard(QAction& estop, QObject* parent)
    : QObject(parent), estop_(estop) {
  QApplication::setAttribute(Qt::AA_DontUseNativeDialogs);
  qApp->installEventFilter(this);
}

EmergencyStopGuard::~EmergencyStopGuard() {
  qApp->removeEventFilter(this);
}

bool EmergencyStopGuard::eventFilter(QObject* watched, QEvent* event) {
  switch (event->type()) {
    case QEvent::ShortcutOverride:
      // Claimed here, so no shortcut (the action's own F12) fires too: the key press that
      // follows comes to this filter whatever has the focus.
      if (!isStopKey(event)) break;
      event->accept();
      return true;
    case QEvent::KeyPress:
      if (!isStopKey(event)) break;
      if (!static_cast<QKeyEvent*>(event)->isAutoRepeat()) estop_.trigger();
      return true;
    case QEvent::KeyRelease:
      return isStopKey(event);
    case QEvent::Polish:
    case QEvent::Show:
      // Polish comes before the dialog's first layout and size; Show catches a dialog that
      // rebuilt its layout since (a message box given more text).
      if (auto* dialog = qobject_cast<QDialog*>(watched); dialog != nullptr && dialog->isWindow())
        addEmergencyStopButton(*dialog, estop_);
      break;
    default:
      break;
  }
  return QObject::eventFilter(watched, event);
}

void styleEmergencyStopButton(QToolButton& button) {
  button.setToolButtonStyle(Qt::ToolButtonTextOnly);
  button.setSizePolicy(QSizePolicy::Fixed, QSizePolicy::Fixed);
  button.setMinimumHeight(40);
  button.setStyleSheet(QStringLiteral(
      "QToolButton { background: #c0171d; color: white; font-weight: bold; font-size: 13pt;"
      " border: 2px solid #7a0e12; border-radius: 4px; padding: 4px 14px; }"
      "QToolButton:pressed { background: #8a1015; }"
      "QToolButton:disabled { background: #d8a3a5; color: #f6e8e8; border-color: #b98486; }"));
}

QToolButton* addEmergencyStopButton(QDialog& dialog, QAction& estop) {
  auto* button = dialog.findChild<QToolButton*>(QString::fromLatin1(kDialogButtonName),
                                                Qt::FindDirectChildrenOnly);
  QLayout* layout = dialog.layout();
  if (button != nullptr && (layout == nullptr || layout->indexOf(button) >= 0)) return button;
  if (button == nullptr) {
    button = new QToolButton(&dialog);
    button->setObjectName(QString::fromLatin1(kDialogButtonName));
    button->setDefaultAction(&estop);
    styleEmergencyStopButton(*button);
  }
  if (auto* grid = qobject_cast<QGridLayout*>(layout)) {
    grid->addWidget(button, grid->rowCount(), 0, 1, -1, Qt::AlignRight);
  } else if (auto* box = qobject_cast<QBoxLayout*>(layout)) {
    box->addWidget(button, 0, Qt::AlignRight);
  } else if (layout != nullptr) {
    layout->addWidget(button);
  } else {
    button->move(0, 0);  // a dialog without a layout: its top-left corner
  }
  return button;
}

}  // namespace hapticon::ui
