// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/live_plots_model.hpp"

#include <algorithm>
#include <cmath>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;

constexpr std::array<Quantity, 3> kEstimateQuantity{Quantity::EstimateQ, Quantity::EstimateQd,
                                                    Quantity::EstimateQdd};
constexpr std::array<Quantity, 3> kTrueQuantity{Quantity::TrueQ, Quantity::TrueQd,
                                                Quantity::TrueQdd};

std::string jointName(int j) {
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
  std::string name(1, 'J');
  name.append(std::to_string(j + 1));
  return name;
}

LivePlotsModel::Series makeSeries(std::string label, SignalId signal, double scale, int joint) {
  LivePlotsModel::Series s;
  s.label = std::move(label);
  s.signal = signal;
  s.scale = scale;
  s.joint = joint;
  s.tag = LivePlotsModel::kNoSlot;
  return s;
}

}  // namespace

LivePlotsModel::LivePlotsModel() {
  buildSeries();
}

int LivePlotsModel::plotCount(View view) {
  switch (view) {
    case View::Estimates:
      return kEstimateRows * kJoints;
    case View::Handle:
      return 4;
    case View::Measured:
      return 2;
  }
  return 0;
}

std::string LivePlotsModel::title(View view, int plot) {
  switch (view) {
    case View::Estimates: {
      static constexpr std::array<const char*, 3> kRow{" angle", " rate", " acceleration"};
      std::string t = jointName(plot % kJoints);
      if (plot % kJoints == 6) t.append(" gripper");
      t.append(kRow[static_cast<std::size_t>(std::clamp(plot / kJoints, 0, 2))]);
      return t;
    }
    case View::Handle: {
      static constexpr std::array<const char*, 4> kTitle{
          "Handle position (base frame)", "Handle velocity (base frame)",
          "Handle acceleration (base frame)", "Handle angular velocity (base frame)"};
      return kTitle[static_cast<std::size_t>(std::clamp(plot, 0, 3))];
    }
    case View::Measured:
      return plot == MeasuredAngles ? "Joint angles: measured (solid) and true (dashed)"
                                    : "Motor torques written by the engine";
  }
  return {};
}

const char* LivePlotsModel::yTitle(View view, int plot) {
  switch (view) {
    case View::Estimates:
      switch (plot / kJoints) {
        case Angle:
          return "[\u00b0]";
        case Rate:
          return "[\u00b0/s]";
        default:
          return "[\u00b0/s\u00b2]";
      }
    case View::Handle:
      switch (plot) {
        case HandlePosition:
          return "[mm]";
        case HandleVelocity:
          return "[mm/s]";
        case HandleAcceleration:
          return "[m/s\u00b2]";
        default:
          return "[\u00b0/s]";
      }
    case View::Measured:
      return plot == MeasuredAngles ? "[\u00b0]" : "[N\u00b7m]";
  }
  return "";
}

double LivePlotsModel::minSpan(View view, int plot) {
  switch (view) {
    case View::Estimates: {
      static constexpr std::array<double, 3> kSpan{2.0, 10.0, 50.0};
      return kSpan[static_cast<std::size_t>(std::clamp(plot / kJoints, 0, 2))];
    }
    case View::Handle: {
      static constexpr std::array<double, 4> kSpan{2.0, 10.0, 0.1, 10.0};
      return kSpan[static_cast<std::size_t>(std::clamp(plot, 0, 3))];
    }
    case View::Measured:
      return plot == MeasuredAngles ? 2.0 : 0.02;
  }
  return 1.0;
}

void LivePlotsModel::setView(View view) {
  view_ = view;
}

void LivePlotsModel::setWindow(double seconds) {
  const double w =
      std::clamp(std::isfinite(seconds) ? seconds : kMaxWindow, kMinWindow, kMaxWindow);
  for (HistoryPlotFeed& f : feeds_)
    f.setWindow(w);
}

void LivePlotsModel::setJoint(int joint) {
  const int j = joint < 0 || joint >= core::kAllJoints ? -1 : joint;
  if (j == joint_) return;
  joint_ = j;
  buildSeries();
}

void LivePlotsModel::setComparison(int slot, const std::string& name) {
  const int s = slot < 0 || slot >= core::kMaxComparisonEstimators ? -1 : slot;
  const std::string n = s < 0 ? std::string() : name;
  if (s == comparison_slot_ && n == comparison_name_) return;
  comparison_slot_ = s;
  comparison_name_ = n;
  buildSeries();
}

void LivePlotsModel::setPrimaryName(const std::string& name) {
  if (name == primary_name_) return;
  primary_name_ = name;
  buildSeries();
}

void LivePlotsModel::setTruth(bool on) {
  if (on == truth_) return;
  truth_ = on;
  buildSeries();
}

void LivePlotsModel::setColumns(View view, int plot, int columns) {
  feed(view).setColumns(plot, columns);
}

void LivePlotsModel::setPaused(bool paused) {
  paused_ = paused;
  for (HistoryPlotFeed& f : feeds_)
    f.setPaused(paused);
}

bool LivePlotsModel::plotShown(View view, int plot) const {
  if (plot < 0 || plot >= plotCount(view)) return false;
  return view != View::Estimates || joint_ < 0 || plot % kJoints == joint_;
}

std::vector<int> LivePlotsModel::shownPlots() const {
  std::vector<int> out;
  for (int p = 0; p < plotCount(view_); ++p) {
    if (plotShown(view_, p)) out.push_back(p);
  }
  return out;
}

void LivePlotsModel::buildSeries() {
  // Estimates. The truth first, so that the estimates are drawn over it.
  HistoryPlotFeed& est = feed(View::Estimates);
  for (int row = 0; row < kEstimateRows; ++row) {
    for (int j = 0; j < kJoints; ++j) {
      std::vector<Series> list;
      if (joint_ < 0 || joint_ == j) {
        // All joints: the chart title names the joint and the legend only the line, so that it
        // fits the grid's narrow charts; one joint: "J3 truth", "J3 nmkf", "J3 ekf".
        const std::string name = joint_ < 0 ? std::string() : jointName(j) + " ";
        const auto r = static_cast<std::size_t>(row);
        if (truth_) {
          Series t = makeSeries(name + "truth", {kTrueQuantity[r], j, -1}, kRadToDeg, j);
          t.truth = true;
          list.push_back(std::move(t));
        }
        // The comparison before the primary: the primary is drawn on top.
        if (comparison_slot_ >= 0) {
          Series cmp = makeSeries(name + comparison_name_,
                                  {kEstimateQuantity[r], j, comparison_slot_}, kRadToDeg, j);
          cmp.tag = comparison_slot_;
          list.push_back(std::move(cmp));
        }
        Series primary = makeSeries(name + (primary_name_.empty() ? "estimate" : primary_name_),
                                    {kEstimateQuantity[r], j, -1}, kRadToDeg, j);
        primary.tag = -1;
        list.push_back(std::move(primary));
      }
      est.setSeries(estimatePlot(row, j), std::move(list));
    }
  }

  // Handle, base frame: m -> mm for the position and velocity; rad -> ° for the rotation.
  static constexpr std::array<const char*, 4> kPrefix{"", "v", "a", "\u03c9"};
  static constexpr std::array<Quantity, 4> kQuantity{Quantity::HandlePosition,
                                                     Quantity::HandleTwist, Quantity::HandleAccel,
                                                     Quantity::HandleTwist};
  static constexpr std::array<int, 4> kOffset{0, 0, 0, 3};
  static constexpr std::array<double, 4> kScale{1000.0, 1000.0, 1.0, kRadToDeg};
  for (std::size_t p = 0; p < 4; ++p) {
    std::vector<Series> list;
    for (int c = 0; c < 3; ++c) {
      std::string label = kPrefix[p];
      label.push_back("xyz"[c]);
      list.push_back(makeSeries(label, {kQuantity[p], kOffset[p] + c, -1}, kScale[p], c));
    }
    feed(View::Handle).setSeries(int(p), std::move(list));
  }

  // Measured angles (the truth for one joint only: seven dashed lines over seven solid ones do
  // not read) and torques.
  std::vector<Series> angles, torques;
  const int j0 = joint_ < 0 ? 0 : joint_;
  const int j1 = joint_ < 0 ? core::kAllJoints : joint_ + 1;
  for (int j = j0; j < j1; ++j) {
    const std::string name = jointName(j);
    if (truth_ && joint_ >= 0) {
      Series t = makeSeries(name + " truth", {Quantity::TrueQ, j, -1}, kRadToDeg, j);
      t.truth = true;
      angles.push_back(std::move(t));
    }
    angles.push_back(makeSeries(name + " measured", {Quantity::MeasuredQ, j, -1}, kRadToDeg, j));
    torques.push_back(makeSeries(name + " \u03c4", {Quantity::Torque, j, -1}, 1.0, j));
  }
  feed(View::Measured).setSeries(MeasuredAngles, std::move(angles));
  feed(View::Measured).setSeries(MeasuredTorques, std::move(torques));
}

bool LivePlotsModel::update(const TelemetryHistory& history) {
  return feed(view_).update(history);
}

bool LivePlotsModel::valueRange(int plot, double& lo, double& hi) const {
  return feed(view_).valueRange(plot, lo, hi);
}

bool LivePlotsModel::robustRange(int plot, double& lo, double& hi) const {
  return feed(view_).robustRange(plot, lo, hi);
}

std::size_t LivePlotsModel::pointCount(int plot) const {
  return feed(view_).pointCount(plot);
}

std::size_t LivePlotsModel::shownPointCount() const {
  std::size_t n = 0;
  for (int p : shownPlots())
    n += pointCount(p);
  return n;
}

std::uint64_t LivePlotsModel::rebuilds() const {
  std::uint64_t n = 0;
  for (const HistoryPlotFeed& f : feeds_)
    n += f.rebuilds();
  return n;
}

}  // namespace hapticon::ui
