// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/zwidth_view_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hapticon::ui {

namespace {
std::string hz(double rate_hz) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f Hz", rate_hz);
  return buf;
}
}  // namespace

std::string groupLabel(const ZWidthGroup& g) {
  return hz(g.rate_hz) + ", hand " + g.hand;
}

std::vector<ZWidthGroup> zwidthGroups(const core::ZWidthBoundary& boundary) {
  std::vector<ZWidthGroup> groups;
  for (const core::ZWidthCurve& c : boundary.curves) {
    const ZWidthGroup g{c.rate_hz, c.hand};
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  std::sort(groups.begin(), groups.end(), [](const ZWidthGroup& a, const ZWidthGroup& b) {
    return a.rate_hz != b.rate_hz ? a.rate_hz < b.rate_hz : a.hand < b.hand;
  });
  return groups;
}

std::vector<ZWidthPlotCurve> measuredCurves(const core::ZWidthBoundary& boundary,
                                            const ZWidthGroup& group) {
  std::vector<ZWidthPlotCurve> out;
  for (const core::ZWidthCurve& c : boundary.curves) {
    if (std::abs(c.rate_hz - group.rate_hz) > 0.5 || c.hand != group.hand) continue;
    out.push_back({ZWidthCurveKind::Measured, c.source, c.points});
  }
  return out;
}

ZWidthPlotCurve defaultCurve(const core::SceneLimits& limits, double b_lo, int points) {
  ZWidthPlotCurve curve;
  curve.kind = ZWidthCurveKind::Default;
  char buf[96];
  std::snprintf(buf, sizeof buf, "default (no measurement): b = %.0f N\u00b7s/m", limits.budget);
  curve.label = buf;
  const double b_hi = limits.budget;
  if (!(b_lo > 0.0) || !(b_hi > b_lo) || points < 2) return curve;
  // Log-spaced up to just below b, then the zero at b itself.
  const double top = b_hi * (1.0 - 1e-3);
  for (int i = 0; i < points; ++i) {
    const double b = b_lo * std::pow(top / b_lo, double(i) / double(points - 1));
    curve.points.push_back(
        {b, core::conservativeStiffness(limits.budget, limits.period, core::kSceneDelayCycles, b)});
  }
  curve.points.push_back({b_hi, 0.0});
  return curve;
}

ZWidthPlotCurve theoryCurve(const core::OneDofPlant& plant, double b_lo, double b_hi, int points) {
  ZWidthPlotCurve curve;
  curve.kind = ZWidthCurveKind::Theory;
  char buf[112];
  std::snprintf(buf, sizeof buf, "1-DoF theory: %.2g kg, %d cycle%s delay", plant.mass,
                plant.delay_cycles, plant.delay_cycles == 1 ? "" : "s");
  curve.label = buf;
  if (core::validate(plant) != nullptr || !(b_lo > 0.0) || !(b_hi > b_lo) || points < 2)
    return curve;
  for (int i = 0; i < points; ++i) {
    const double b = b_lo * std::pow(b_hi / b_lo, double(i) / double(points - 1));
    const double k = core::exactMaxStiffness(plant, b);
    curve.points.push_back({b, k});
    if (k <= 0.0) break;
  }
  return curve;
}

core::ZWidthBoundary boundaryFromSweep(const core::ZWidthResult& result) {
  core::ZWidthBoundary b;
  for (const core::ZWidthSweepCurve& c : result.curves) {
    core::ZWidthCurve out;
    out.rate_hz = c.rate_hz;
    out.source = c.source;
    out.hand = core::toString(c.hand);
    for (const core::ZWidthBoundaryPoint& p : c.boundary)
      if (p.done && p.max_stiffness > 0.0) out.points.push_back({p.damping, p.max_stiffness});
    if (!out.points.empty()) b.curves.push_back(std::move(out));
  }
  return b;
}

core::ZWidthLimit sceneZWidthLimit(const core::ZWidthBoundary& boundary,
                                   const core::SceneLimits& limits, const std::string& source) {
  return core::zwidthLimit(boundary, limits.rate_hz, source, core::kSceneDelayCycles,
                           limits.budget);
}

std::vector<ZWidthPlotElement> sceneElements(const core::HapticScene& scene,
                                             const core::ZWidthLimit& limit) {
  std::vector<ZWidthPlotElement> out;
  const auto add = [&](const char* name, bool enabled, double k, double b) {
    if (!enabled) return;
    const double allowed = core::allowedStiffness(limit, b);
    out.push_back({name, k, b, allowed, k <= allowed});
  };
  add("wall", scene.wall.enabled, scene.wall.stiffness, scene.wall.damping);
  add("sphere", scene.sphere.enabled, scene.sphere.stiffness, scene.sphere.damping);
  add("spring", scene.spring.enabled, scene.spring.stiffness, scene.spring.damping);
  return out;
}

}  // namespace hapticon::ui
