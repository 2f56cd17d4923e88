// SPDX-License-Identifier: MIT
#pragma once
// Private to ui/src/streams: the rich-text pieces of the Streams tab's status read-outs (the command port's and the DDS
// group's): a two-column table of name/value rows, bold values, counts.
//
// Threads: GUI thread.

#include <QString>
#include <cstdint>

namespace hapticon::ui::status_html {

inline QString row(const QString& name, const QString& value) {
  return QStringLiteral("<tr><td>%1</td><td>&nbsp;&nbsp;</td><td>%2</td></tr>")
      .arg(name.toHtmlEscaped(), value);
}

inline QString table(const QString& rows) {
  return QStringLiteral("<table cellspacing='1'>") + rows + QStringLiteral("</table>");
}

inline QString bold(const QString& s) {
  return QStringLiteral("<b>") + s.toHtmlEscaped() + QStringLiteral("</b>");
}

inline QString count(std::uint64_t n) {
  return QString::number(n);
}

}  // namespace hapticon::ui::status_html
