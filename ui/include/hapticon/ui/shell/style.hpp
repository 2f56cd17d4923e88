// SPDX-License-Identifier: MIT
#pragma once
// The console's look: Fusion style, a light palette with dark text, DejaVu fonts, and the
// colours the mechanism drawings share. Threads: GUI thread only.

#include <QColor>
#include <QFont>

class QApplication;

namespace hapticon::ui {

// Sets Fusion, the light palette and the application font.
void applyConsoleStyle(QApplication& app);

// Monospace font for numeric readouts, at the application's point size plus `delta_points`.
QFont monospaceFont(int delta_points = 0);

// Colours shared by drawings and legends.
namespace palette {
inline const QColor kBase{0x9a, 0xa3, 0xad};
inline const QColor kUpperArm{0x1f, 0x5f, 0xbf};
inline const QColor kForearm{0xe0, 0x7b, 0x10};
inline const QColor kPlatform{0x2e, 0x8b, 0x57};
inline const QColor kWrist{0x7b, 0x3f, 0xa8};
inline const QColor kHandle{0xc6, 0x28, 0x28};
inline const QColor kError{0xc6, 0x28, 0x28};
inline const QColor kOk{0x2e, 0x7d, 0x32};
inline const QColor kGrid{0xe6, 0xe9, 0xed};
inline const QColor kAxis{0x45, 0x4d, 0x57};
}  // namespace palette

}  // namespace hapticon::ui
