// SPDX-License-Identifier: MIT
#pragma once
// A panel that is computing something its picture depends on (e.g. an analysis run started when
// the tab was first shown) marks itself busy; the console's --screenshot waits until no panel is
// busy (with a timeout) before it renders the window. The mark is a dynamic property on the
// panel widget, so MainWindow and console.cpp need no knowledge of the panel types.
//
// Threads: GUI thread only.

#include <QString>
#include <functional>

class QWidget;

namespace hapticon::ui {

class MainWindow;

inline constexpr const char* kPanelBusyProperty = "hapticonBusy";

void setPanelBusy(QWidget* panel, bool busy);
bool isPanelBusy(const QWidget* panel);
// Ids of the window's panels that are busy now.
QStringList busyPanels(const MainWindow& window);
// Calls `then(timed_out)` from the event loop as soon as no panel of `window` is busy, or after
// `timeout_ms` with timed_out = true. Polls every 50 ms; returns at once.
void whenPanelsIdle(MainWindow& window, int timeout_ms, std::function<void(bool timed_out)> then);

}  // namespace hapticon::ui
