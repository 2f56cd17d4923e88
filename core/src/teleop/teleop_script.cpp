// SPDX-License-Identifier: MIT
// The bench's operator script (teleop_bench.hpp): piecewise raised-cosine moves of the hand's
// target between free motion, the wall press and the soft press.

#include <algorithm>
#include <cmath>

#include "hapticon/core/teleop/teleop_bench.hpp"

namespace hapticon::core::teleop {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCycle = 10.0;  // [s]

// A raised-cosine move from a to b over [t0, t0 + d], evaluated at t.
HandTarget move(const Vec3& a, const Vec3& b, double t0, double d, double t) {
  const double u = std::clamp((t - t0) / d, 0.0, 1.0);
  HandTarget h;
  h.position = a + (b - a) * (0.5 - 0.5 * std::cos(kPi * u));
  h.velocity = (b - a) * (0.5 * kPi * std::sin(kPi * u) / d);
  return h;
}

// Free motion around the start: a Lissajous figure that starts and ends at rest at the origin.
HandTarget lissajous(double amplitude, double tau) {
  const double w = 2.0 * kPi * 0.5;
  HandTarget h;
  h.position = Vec3(0.25 * amplitude * std::sin(2.0 * w * tau) * std::sin(w * tau),
                    amplitude * std::sin(w * tau) * std::sin(w * tau),
                    0.75 * amplitude * std::sin(w * tau) * std::sin(0.5 * w * tau));
  h.velocity = Vec3(0.25 * amplitude * w *
                        (2.0 * std::cos(2.0 * w * tau) * std::sin(w * tau) +
                         std::sin(2.0 * w * tau) * std::cos(w * tau)),
                    amplitude * w * std::sin(2.0 * w * tau),
                    0.75 * amplitude * w *
                        (std::cos(w * tau) * std::sin(0.5 * w * tau) +
                         0.5 * std::sin(w * tau) * std::cos(0.5 * w * tau)));
  return h;
}

}  // namespace

HandTarget TeleopScript::at(double t, ScriptPhase* phase) const {
  ScriptPhase ph = ScriptPhase::Free;
  HandTarget h;
  const int cycle = static_cast<int>(std::floor(t / kCycle));
  const double tau = t - kCycle * cycle;
  const Vec3 origin = Vec3::Zero();
  const Vec3 wall(-p_.wall_depth, 0.0, 0.0);
  const Vec3 soft = p_.soft_above + Vec3(-p_.soft_depth, 0.0, 0.0);
  // Within a cycle: free motion [0, 2), the wall's approach [2, 3.2) and hold [3.2, 6.2), over
  // to the soft object [6.2, 6.8), its approach [6.8, 7.4) and hold [7.4, 9.2), back and rest.
  if (t < 0.0 || cycle >= p_.cycles) {
    h.position = origin;
  } else if (tau < 2.0) {
    h = lissajous(p_.free_amplitude, tau);
  } else if (tau < 3.2) {
    h = move(origin, wall, 2.0, 1.2, tau);
    ph = ScriptPhase::WallApproach;
  } else if (tau < kWallHoldEnd) {
    h.position = wall;
    ph = ScriptPhase::WallHold;
  } else if (tau < 6.8) {
    h = move(wall, p_.soft_above, kWallHoldEnd, 0.6, tau);
  } else if (tau < 7.4) {
    h = move(p_.soft_above, soft, 6.8, 0.6, tau);
    ph = ScriptPhase::SoftApproach;
  } else if (tau < kSoftHoldEnd) {
    h.position = soft;
    ph = ScriptPhase::SoftHold;
  } else if (tau < 9.7) {
    h = move(soft, origin, kSoftHoldEnd, 0.5, tau);
  } else {
    h.position = origin;
  }
  if (phase != nullptr) *phase = ph;
  return h;
}

}  // namespace hapticon::core::teleop
