// SPDX-License-Identifier: MIT
// hapticon: the operator console. Options, exit status: see hapticon/ui/shell/console.hpp.
#include <QApplication>

#include "hapticon/ui/shell/console.hpp"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("hapticon"));
  QApplication::setOrganizationName(QStringLiteral("Hapticon"));
  return hapticon::ui::runConsole(app, QApplication::arguments());
}
