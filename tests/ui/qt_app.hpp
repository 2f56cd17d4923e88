// SPDX-License-Identifier: MIT
#pragma once
// One QApplication for the whole hapticon_ui_tests executable (the offscreen platform is set by
// CTest), plus a guard that records Qt warnings so a test can fail on any.

#include <QApplication>
#include <QString>
#include <QStringList>

namespace hapticon::test {

inline QApplication& qtApp() {
  static int argc = 1;
  static char name[] = "hapticon_ui_tests";
  static char* argv[] = {name, nullptr};
  static QApplication* app = [] {
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    return new QApplication(argc, argv);
  }();
  return *app;
}

// Collects Qt warnings, criticals and fatals while alive. The offscreen platform's notice that it
// cannot propagate size hints is not about our code and is ignored.
class QtWarningGuard {
 public:
  QtWarningGuard() {
    messages() = QStringList();
    previous_ = qInstallMessageHandler(&QtWarningGuard::handler);
  }
  ~QtWarningGuard() { qInstallMessageHandler(previous_); }
  QtWarningGuard(const QtWarningGuard&) = delete;
  QtWarningGuard& operator=(const QtWarningGuard&) = delete;

  QStringList warnings() const { return messages(); }

 private:
  static QStringList& messages() {
    static QStringList list;
    return list;
  }
  static void handler(QtMsgType type, const QMessageLogContext&, const QString& text) {
    if (type == QtDebugMsg || type == QtInfoMsg) return;
    if (text.contains(QStringLiteral("propagateSizeHints"))) return;
    messages().push_back(text);
  }
  QtMessageHandler previous_ = nullptr;
};

}  // namespace hapticon::test
