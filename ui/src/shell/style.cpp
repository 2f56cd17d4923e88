// SPDX-License-Identifier: MIT
#include "hapticon/ui/shell/style.hpp"

#include <QApplication>
#include <QFontDatabase>
#include <QPalette>
#include <QStyle>
#include <QStyleFactory>

namespace hapticon::ui {

void applyConsoleStyle(QApplication& app) {
  if (QStyle* fusion = QStyleFactory::create(QStringLiteral("Fusion"))) app.setStyle(fusion);
  QPalette pal = app.style()->standardPalette();
  pal.setColor(QPalette::Window, QColor(0xf3, 0xf4, 0xf6));
  pal.setColor(QPalette::Base, Qt::white);
  pal.setColor(QPalette::AlternateBase, QColor(0xf7, 0xf8, 0xfa));
  pal.setColor(QPalette::WindowText, QColor(0x1d, 0x23, 0x2b));
  pal.setColor(QPalette::Text, QColor(0x1d, 0x23, 0x2b));
  pal.setColor(QPalette::Button, QColor(0xe9, 0xeb, 0xee));
  pal.setColor(QPalette::ButtonText, QColor(0x1d, 0x23, 0x2b));
  pal.setColor(QPalette::Highlight, QColor(0x1f, 0x5f, 0xbf));
  pal.setColor(QPalette::HighlightedText, Qt::white);
  pal.setColor(QPalette::ToolTipBase, QColor(0xff, 0xff, 0xe8));
  pal.setColor(QPalette::ToolTipText, QColor(0x1d, 0x23, 0x2b));
  pal.setColor(QPalette::Disabled, QPalette::WindowText, QColor(0x9a, 0xa0, 0xa8));
  pal.setColor(QPalette::Disabled, QPalette::ButtonText, QColor(0x9a, 0xa0, 0xa8));
  pal.setColor(QPalette::Disabled, QPalette::Text, QColor(0x9a, 0xa0, 0xa8));
  app.setPalette(pal);
  QFont font(QStringLiteral("DejaVu Sans"));
  font.setStyleHint(QFont::SansSerif);
  font.setPointSize(9);
  app.setFont(font);
}

QFont monospaceFont(int delta_points) {
  QFont font(QStringLiteral("DejaVu Sans Mono"));
  font.setStyleHint(QFont::Monospace);
  font.setFixedPitch(true);
  const int base = QApplication::font().pointSize();
  font.setPointSize((base > 0 ? base : 9) + delta_points);
  return font;
}

}  // namespace hapticon::ui
