// SPDX-License-Identifier: MIT
#pragma once
// The Haptics tab's Z-width view as data (docs/haptics.md, "The Haptics tab"): the K-B plane's
// curves and points, computed by core (zwidth_boundary.hpp) and only arranged here.
//
//   - one measured boundary per velocity source, for the (rate, hand) group shown: from the
//     connected device's description (its `zwidth` section) or from a Measure run;
//   - the conservative default the scene uses when nothing is measured: the scene's passivity
//     condition, K <= (b - B) / ((1/2 + delay) T), with the damping b the scene's limits count on;
//   - the scene's enabled elements as points (K, B), each marked inside (K <= the stiffness the
//     scene's limit allows at its B) or outside.
//
// Units: stiffness K [N/m], damping B [N·s/m]. Plain C++ (no Qt). Threads: any, one at a time.

#include <string>
#include <vector>

#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/haptics/zwidth.hpp"
#include "hapticon/core/haptics/zwidth_boundary.hpp"

namespace hapticon::ui {

enum class ZWidthCurveKind { Measured, Theory, Default };

struct ZWidthPlotCurve {
  ZWidthCurveKind kind = ZWidthCurveKind::Measured;
  std::string label;                      // the legend's text ("nmkf", "1-DoF theory ...")
  std::vector<core::ZWidthPoint> points;  // increasing damping
};

struct ZWidthPlotElement {
  std::string name;        // "wall", "sphere", "spring"
  double stiffness = 0.0;  // K [N/m]
  double damping = 0.0;    // B [N·s/m]
  double allowed = 0.0;    // the limit's K at this B [N/m]
  bool inside = false;     // stiffness <= allowed
};

// A (rate, hand) group of measured curves, as the view's selector lists them.
struct ZWidthGroup {
  double rate_hz = 1000.0;
  std::string hand = core::kHandReleased;
  bool operator==(const ZWidthGroup&) const = default;
};
std::string groupLabel(const ZWidthGroup& g);  // "1000 Hz, hand released"

struct ZWidthPlotData {
  std::vector<ZWidthPlotCurve> curves;  // measured first (one per source), then theory, default
  std::vector<ZWidthPlotElement> elements;
  std::string limit_description;  // what the elements were checked against (one line)
};

// The groups present in `boundary`, sorted by rate then hand.
std::vector<ZWidthGroup> zwidthGroups(const core::ZWidthBoundary& boundary);

// The measured curves of `group` (one per source, in the boundary's order).
std::vector<ZWidthPlotCurve> measuredCurves(const core::ZWidthBoundary& boundary,
                                            const ZWidthGroup& group);

// The scene's default limit as a curve over [b_lo, b): conservativeStiffness at `points`
// log-spaced dampings, ending at B = b (where K reaches 0).
ZWidthPlotCurve defaultCurve(const core::SceneLimits& limits, double b_lo, int points = 48);

// The limit the scene's elements are checked against: the description's curve for the
// rendering's velocity source at the limits' rate (hand released) with its margin, else the
// scene's default (the damping its limits count on).
core::ZWidthLimit sceneZWidthLimit(const core::ZWidthBoundary& boundary,
                                   const core::SceneLimits& limits, const std::string& source);

// The exact discrete-time boundary of a sampled wall on a 1-DoF plant (core::exactMaxStiffness,
// the closed loop's eigenvalues) at `points` dampings log-spaced over [b_lo, b_hi], up to the
// first damping with no stable stiffness (K = 0, kept as the curve's end).
ZWidthPlotCurve theoryCurve(const core::OneDofPlant& plant, double b_lo, double b_hi,
                            int points = 32);

// A Measure run's result as boundaries (one curve per source, rate and hand): the searches that
// finished with a stable stiffness (a cancelled run keeps those that finished).
core::ZWidthBoundary boundaryFromSweep(const core::ZWidthResult& result);

// The enabled elements of `scene` checked against `limit`.
std::vector<ZWidthPlotElement> sceneElements(const core::HapticScene& scene,
                                             const core::ZWidthLimit& limit);

}  // namespace hapticon::ui
