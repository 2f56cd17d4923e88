#include "hapticon/ui/live_plots_model.hpp"

#include <algorithm>
#include <cmath>

#include "hapticon/core/device_model.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;
constexpr std::size_t kSpareColumns = 4;  // the window spans columns + 1 grid columns

}  // namespace

LivePlotsModel::LivePlotsModel() {
  buildSeries();
}

const char* LivePlotsModel::yTitle(int plot) {
  switch (plot) {
    case Positions:
      return "joint angle [\u00b0]";
    case Handle:
      return "handle position [mm]";
    default:
      return "motor torque [N\u00b7m]";
  }
}

void LivePlotsModel::setWindow(double seconds) {
  const double w =
      std::clamp(std::isfinite(seconds) ? seconds : kMaxWindow, kMinWindow, kMaxWindow);
  if (w == window_) return;
  window_ = w;
  configureDecimators();
}

void LivePlotsModel::setJoint(int joint) {
  const int j = joint < 0 || joint >= core::kAllJoints ? -1 : joint;
  if (j == joint_) return;
  joint_ = j;
  buildSeries();
}

void LivePlotsModel::setColumns(int plot, int columns) {
  if (plot < 0 || plot >= kPlotCount) return;
  const int c = std::clamp(columns, 1, 10000);
  if (c == columns_[static_cast<std::size_t>(plot)]) return;
  columns_[static_cast<std::size_t>(plot)] = c;
  configureDecimators();
}

void LivePlotsModel::buildSeries() {
  for (auto& s : series_)
    s.clear();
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
    series_[Positions].push_back(std::move(meas));
    Series truth;
    truth.label = name;
    truth.label.append(" true");
    truth.signal = {Quantity::TrueQ, j, -1};
    truth.scale = kRadToDeg;
    truth.joint = j;
    truth.truth = true;
    series_[Positions].push_back(std::move(truth));
    Series tau;
    tau.label = name;
    tau.signal = {Quantity::Torque, j, -1};
    tau.joint = j;
    series_[Torques].push_back(std::move(tau));
  }
  for (int c = 0; c < 3; ++c) {
    Series h;
    h.label = std::string(1, "xyz"[c]);
    h.signal = {Quantity::HandlePosition, c, -1};
    h.scale = 1000.0;
    h.joint = c;
    series_[Handle].push_back(std::move(h));
  }
  configureDecimators();
}

void LivePlotsModel::configureDecimators() {
  for (int p = 0; p < kPlotCount; ++p) {
    const int cols = columns_[static_cast<std::size_t>(p)];
    for (Series& s : series_[static_cast<std::size_t>(p)]) {
      s.decimator.configure(window_ / cols, static_cast<std::size_t>(cols) + kSpareColumns);
      s.points.clear();
    }
  }
  dirty_ = true;
}

void LivePlotsModel::refill(const TelemetryHistory& history) {
  const double t1 = history.newestTime();
  const auto [a, b] = history.range(t1 - window_ - window_ / 100.0, t1);
  for (auto& plot : series_) {
    for (Series& s : plot) {
      s.decimator.clear();
      const double k = s.scale;
      core::StreamingMinMax& d = s.decimator;
      history.forEach(s.signal, a, b,
                      [&d, k](double t, float v) { d.add(t, k * static_cast<double>(v)); });
    }
  }
  consumed_ = b;
  ++rebuilds_;
}

bool LivePlotsModel::update(const TelemetryHistory& history) {
  if (paused_) return false;
  if (history.empty()) {
    bool had = false;
    for (auto& plot : series_) {
      for (Series& s : plot) {
        had = had || !s.points.empty();
        s.points.clear();
        s.decimator.clear();
      }
    }
    consumed_ = 0;
    generation_ = history.generation();
    return had;
  }
  const bool lost = consumed_ < history.firstSequence() || consumed_ > history.endSequence();
  if (dirty_ || lost || generation_ != history.generation()) {
    refill(history);
    dirty_ = false;
    generation_ = history.generation();
  } else if (consumed_ == history.endSequence()) {
    return false;
  } else {
    const std::uint64_t end = history.endSequence();
    for (auto& plot : series_) {
      for (Series& s : plot) {
        const double k = s.scale;
        core::StreamingMinMax& d = s.decimator;
        history.forEach(s.signal, consumed_, end,
                        [&d, k](double t, float v) { d.add(t, k * static_cast<double>(v)); });
      }
    }
    consumed_ = end;
  }
  t1_ = history.newestTime();
  const double t0 = t1_ - window_;
  for (auto& plot : series_) {
    for (Series& s : plot) {
      s.points.clear();
      s.decimator.collect(t0, t1_, [&s](const core::DecimatedPoint& p) { s.points.push_back(p); });
    }
  }
  return true;
}

bool LivePlotsModel::valueRange(int plot, double& lo, double& hi) const {
  bool any = false;
  for (const Series& s : series(plot)) {
    for (const core::DecimatedPoint& p : s.points) {
      if (!any) {
        lo = hi = p.v;
        any = true;
      } else {
        lo = std::min(lo, p.v);
        hi = std::max(hi, p.v);
      }
    }
  }
  return any;
}

std::size_t LivePlotsModel::pointCount(int plot) const {
  std::size_t n = 0;
  for (const Series& s : series(plot))
    n += s.points.size();
  return n;
}

}  // namespace hapticon::ui
