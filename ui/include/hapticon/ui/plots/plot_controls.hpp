// SPDX-License-Identifier: MIT
#pragma once
// PlotControls: the row above the console's rolling plots (Live plots, Tuning): a joint chooser
// (optionally with "All joints", data -1; else joint index 0..6, joint 7 named the gripper), a
// window chooser (data: seconds), and a checkable Pause button. The panels connect the widgets
// to their own models; this only builds them, so the two rows look and read alike.
//
// Threads: GUI thread only.

#include <QString>
#include <span>

class QComboBox;
class QHBoxLayout;
class QPushButton;

namespace hapticon::ui {

struct PlotControls {
  QComboBox* joint = nullptr;
  QComboBox* window = nullptr;
  QPushButton* pause = nullptr;
};

// Adds "Joint: [..]  Window: [..]  [Pause]" to `row`. Object names are prefix + "Joint",
// "Window" and "Pause" (e.g. "plotJoint"), for tests and style sheets.
PlotControls addPlotControls(QHBoxLayout* row, const QString& object_prefix, bool all_joints_item,
                             std::span<const double> windows_s, const QString& pause_tooltip);

}  // namespace hapticon::ui
