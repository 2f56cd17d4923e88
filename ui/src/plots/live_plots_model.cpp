// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/live_plots_model.hpp"

#include <algorithm>
#include <cmath>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;

}  // namespace

LivePlotsModel::LivePlotsModel() {
  buildSeries();
}

const char* LivePlotsModel::yTitle(int plot) {
  switch (plot) {
    case Positions:
      return "[\u00b0]";
    case Handle:
      return "[mm]";
    default:
      return "[N\u00b7m]";
  }
}

void LivePlotsModel::setWindow(double seconds) {
  feed_.setWindow(
      std::clamp(std::isfinite(seconds) ? seconds : kMaxWindow, kMinWindow, kMaxWindow));
}

void LivePlotsModel::setJoint(int joint) {
  const int j = joint < 0 || joint >= core::kAllJoints ? -1 : joint;
  if (j == joint_) return;
  joint_ = j;
  buildSeries();
}

void LivePlotsModel::setColumns(int plot, int columns) {
  feed_.setColumns(plot, columns);
}

void LivePlotsModel::buildSeries() {
  std::vector<Series> positions, handle, torques;
  const int j0 = joint_ < 0 ? 0 : joint_;
  const int j1 = joint_ < 0 ? core::kAllJoints : joint_ + 1;
  for (int j = j0; j < j1; ++j) {
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
    std::string name(1, 'J');
    name.append(std::to_string(j + 1));
    Series meas;
    meas.label = name;
    meas.label.append(" measured");
    meas.signal = {Quantity::MeasuredQ, j, -1};
    meas.scale = kRadToDeg;
    meas.joint = j;
    positions.push_back(std::move(meas));
    Series truth;
    truth.label = name;
    truth.label.append(" true");
    truth.signal = {Quantity::TrueQ, j, -1};
    truth.scale = kRadToDeg;
    truth.joint = j;
    truth.truth = true;
    positions.push_back(std::move(truth));
    Series tau;
    tau.label = name;
    tau.signal = {Quantity::Torque, j, -1};
    tau.joint = j;
    torques.push_back(std::move(tau));
  }
  for (int c = 0; c < 3; ++c) {
    Series h;
    h.label = std::string(1, "xyz"[c]);
    h.signal = {Quantity::HandlePosition, c, -1};
    h.scale = 1000.0;
    h.joint = c;
    handle.push_back(std::move(h));
  }
  feed_.setSeries(Positions, std::move(positions));
  feed_.setSeries(Handle, std::move(handle));
  feed_.setSeries(Torques, std::move(torques));
}

bool LivePlotsModel::update(const TelemetryHistory& history) {
  return feed_.update(history);
}

bool LivePlotsModel::valueRange(int plot, double& lo, double& hi) const {
  return feed_.valueRange(plot, lo, hi);
}

std::size_t LivePlotsModel::pointCount(int plot) const {
  return feed_.pointCount(plot);
}

}  // namespace hapticon::ui
