// SPDX-License-Identifier: MIT
#pragma once
// What the pieces of the Tuning tab (panel, plots, score table) share: the slot colours and
// labels, the plotted signals' units, and the rate the scores are computed at.
//
// Threads: GUI thread only.

#include <QColor>
#include <QString>
#include <array>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui::detail {

inline constexpr double kRadToDeg = 180.0 / core::kPi;
// One colour per estimator slot: index slot + 1 (the primary, slot -1, first).
inline const std::array<QColor, 9> kSlotColours{
    QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e), QColor(0x2c, 0xa0, 0x2c),
    QColor(0xd6, 0x27, 0x28), QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
    QColor(0xe3, 0x77, 0xc2), QColor(0x7f, 0x7f, 0x7f), QColor(0xbc, 0xbd, 0x22)};
// Units of the plotted position, velocity and acceleration.
inline constexpr std::array<const char*, 3> kSignalUnit{"\u00b0", "\u00b0/s", "\u00b0/s\u00b2"};

// "nmkf (primary)" for slot -1, else the estimator's name.
inline QString slotLabel(int slot, const std::string& estimator) {
  return slot < 0 ? QStringLiteral("%1 (primary)").arg(QString::fromStdString(estimator))
                  : QString::fromStdString(estimator);
}

// The running engine's rate [Hz], or the configured one while there is no engine.
inline double engineRate(const EngineController& controller) {
  const core::Engine* e = controller.engine();
  return e != nullptr ? e->options().rate_hz : controller.settings().config.rate_hz;
}

}  // namespace hapticon::ui::detail
