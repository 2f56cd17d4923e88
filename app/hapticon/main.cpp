// SPDX-License-Identifier: MIT
// hapticon: the operator console. Options, exit status: see hapticon/ui/shell/console.hpp.
#include <QApplication>
#include <QCoreApplication>
#include <cstdio>
#include <cstring>

#include "hapticon/ui/shell/console.hpp"

namespace {

// --help and --version are answered from a QCoreApplication, which loads no platform plugin, so
// they work without a display (help2man runs them at build time).
bool asksForTextOnly(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "-h") == 0 || std::strcmp(argv[i], "--help") == 0 ||
        std::strcmp(argv[i], "--version") == 0)
      return true;
  }
  return false;
}

// The exit status, or -1 when the word was an option's value after all (`--tab --help`).
int printText(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  QCoreApplication::setApplicationName(QStringLiteral("hapticon"));
  const auto parsed = hapticon::ui::parseConsoleOptions(QCoreApplication::arguments());
  if (parsed.action == hapticon::ui::ParsedOptions::Action::Run) return -1;
  const bool error = parsed.action == hapticon::ui::ParsedOptions::Action::Error;
  std::fprintf(error ? stderr : stdout, "%s%s\n", error ? "hapticon: " : "",
               parsed.message.toLocal8Bit().constData());
  return error ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (asksForTextOnly(argc, argv)) {
    if (const int status = printText(argc, argv); status >= 0) return status;
  }
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("hapticon"));
  QApplication::setOrganizationName(QStringLiteral("Hapticon"));
  return hapticon::ui::runConsole(app, QApplication::arguments());
}
