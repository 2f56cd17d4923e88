// SPDX-License-Identifier: MIT
#pragma once
// Acts inside the console's modal dialogs while their exec() runs: a 1 ms timer looks for the
// active modal widget and hands it to `act` each time it is (again) on top, with the number of
// times it was before. `act` must not block: it closes a dialog (or answers it, which may open
// the next one) through queued calls, so the timer keeps running in every nested event loop.
// Also the e-stop checks every dialog test shares: the dialog's red button, and the stop.

#include <QApplication>
#include <QPointer>
#include <QStringList>
#include <QTimer>
#include <QWidget>
#include <functional>
#include <utility>

namespace hapticon::test {

class ModalProbe {
 public:
  using Act = std::function<void(QWidget& dialog, int visits)>;
  explicit ModalProbe(Act act) : act_(std::move(act)) {
    timer_.setInterval(1);
    QObject::connect(&timer_, &QTimer::timeout, [this] { poll(); });
    timer_.start();
  }
  // Window titles of the dialogs seen, in order, each once.
  const QStringList& seen() const { return seen_; }
  void clear() { seen_.clear(); }

 private:
  void poll() {
    QWidget* w = QApplication::activeModalWidget();
    if (w == nullptr || !w->isVisible() || w == busy_) return;
    const int visits = w->property("modalProbeVisits").toInt();
    w->setProperty("modalProbeVisits", visits + 1);
    if (visits == 0) seen_ << w->windowTitle();
    busy_ = w;
    act_(*w, visits);
    // Not again until what `act` queued has run (the dialog stays on top until then): posted
    // after it, so it runs after it.
    QMetaObject::invokeMethod(
        &timer_, [this] { busy_ = nullptr; }, Qt::QueuedConnection);
  }

  Act act_;
  QTimer timer_;
  QStringList seen_;
  QPointer<QWidget> busy_;
};

}  // namespace hapticon::test
