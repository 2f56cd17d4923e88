// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/plot_controls.hpp"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>

#include "hapticon/core/model/types.hpp"

namespace hapticon::ui {

PlotControls addPlotControls(QHBoxLayout* row, const QString& object_prefix, bool all_joints_item,
                             std::span<const double> windows_s, const QString& pause_tooltip) {
  PlotControls c;
  row->addWidget(new QLabel(QStringLiteral("Joint:")));
  c.joint = new QComboBox;
  c.joint->setObjectName(object_prefix + QStringLiteral("Joint"));
  if (all_joints_item) c.joint->addItem(QStringLiteral("All joints"), -1);
  for (int j = 0; j < core::kAllJoints; ++j) {
    c.joint->addItem(
        j == 6 ? QStringLiteral("Joint 7 (gripper)") : QStringLiteral("Joint %1").arg(j + 1), j);
  }
  row->addWidget(c.joint);
  row->addSpacing(12);
  row->addWidget(new QLabel(QStringLiteral("Window:")));
  c.window = new QComboBox;
  c.window->setObjectName(object_prefix + QStringLiteral("Window"));
  for (double w : windows_s)
    c.window->addItem(QStringLiteral("%1 s").arg(w), w);
  row->addWidget(c.window);
  row->addSpacing(12);
  c.pause = new QPushButton(QStringLiteral("Pause"));
  c.pause->setObjectName(object_prefix + QStringLiteral("Pause"));
  c.pause->setCheckable(true);
  c.pause->setToolTip(pause_tooltip);
  row->addWidget(c.pause);
  return c;
}

}  // namespace hapticon::ui
