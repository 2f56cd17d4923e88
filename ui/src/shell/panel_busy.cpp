// SPDX-License-Identifier: MIT
#include "hapticon/ui/shell/panel_busy.hpp"

#include <QElapsedTimer>
#include <QStringList>
#include <QTimer>
#include <QVariant>
#include <QWidget>
#include <memory>

#include "hapticon/ui/shell/main_window.hpp"

namespace hapticon::ui {

void setPanelBusy(QWidget* panel, bool busy) {
  if (panel != nullptr) panel->setProperty(kPanelBusyProperty, busy);
}

bool isPanelBusy(const QWidget* panel) {
  return panel != nullptr && panel->property(kPanelBusyProperty).toBool();
}

QStringList busyPanels(const MainWindow& window) {
  QStringList busy;
  for (const QString& id : window.panelIds()) {
    if (isPanelBusy(window.panel(id))) busy << id;
  }
  return busy;
}

void whenPanelsIdle(MainWindow& window, int timeout_ms, std::function<void(bool)> then) {
  if (busyPanels(window).isEmpty()) {
    QTimer::singleShot(0, &window, [then] { then(false); });
    return;
  }
  auto* timer = new QTimer(&window);
  auto clock = std::make_shared<QElapsedTimer>();
  clock->start();
  timer->setInterval(50);
  QObject::connect(timer, &QTimer::timeout, &window, [&window, timer, clock, timeout_ms, then] {
    const bool idle = busyPanels(window).isEmpty();
    const bool late = clock->elapsed() >= timeout_ms;
    if (!idle && !late) return;
    timer->stop();
    timer->deleteLater();
    then(!idle);
  });
  timer->start();
}

}  // namespace hapticon::ui
