// SPDX-License-Identifier: MIT
#pragma once
// Private pieces of the Z-width bench shared by its files: the wall test's observation and
// classification, the wall's normal, the encoder count at the handle, the self-tuning warm-up.

#include <algorithm>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "hapticon/core/haptics/zwidth.hpp"

namespace hapticon::core::detail {

// The grasping hand's force on the handle [N], base frame: its spring and damper pull toward the
// reference (x_ref [m], v_ref [m/s]), and it carries its own weight (g [m/s²]).
inline Vec3 handForce(const HandModel& h, const Vec3& x_ref, const Vec3& v_ref, const Vec3& x,
                      const Vec3& v, const Vec3& g) {
  return h.stiffness * (x_ref - x) + h.damping * (v_ref - v) - h.mass * g;
}

// Into free space: against gravity (a floor under the handle).
Vec3 wallNormal(const DeviceModel& m);
// The handle's displacement along n for one encoder count of the delta joint that moves it most
// along n, at pose q [m].
double handleCount(const DeviceModel& m, const Vec7& q, const Vec3& n);

struct Span {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double x) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  double span() const { return hi >= lo ? hi - lo : 0.0; }
};

// The last two seconds of a wall test and the verdict (docs/haptics.md, "The criterion").
struct WallObserver {
  double duration = 0.0;
  double threshold = 0.0;
  Span last, previous;
  double energy_last = 0.0;
  double depth_sum = 0.0;
  long depth_count = 0;
  bool diverged = false;

  void begin(double duration_s, double threshold_m);
  // t [s]; the true position along the normal from the wall's surface [m] (< 0 inside).
  void add(double t, double normal_position);
  // The work the wall's held force did on the handle over the step that started at t [J]: the
  // force times the true displacement over the step (exact for a zero-order hold).
  void addWork(double t, double work);
  WallTest classify(double decay_ratio) const;
};

// The self-tuning warm-up: the source's own self-tuning (adapt = 1) run on the 7-DoF plant while
// the grasping hand taps a wall rendered with the window; returns its adaptive parameters.
std::vector<std::pair<std::string, double>> selfTuneOnWarmup(const DeviceModel& m,
                                                             const ZWidthSettings& s,
                                                             const VelocitySource& source,
                                                             double rate_hz);

}  // namespace hapticon::core::detail
