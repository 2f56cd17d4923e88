// SPDX-License-Identifier: MIT
// The measured Z-width boundary (zwidth_boundary.hpp): lookup, validation and the allowed
// stiffness, interpolated in log K against log B.
#include "hapticon/core/haptics/zwidth_boundary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hapticon::core {

const ZWidthCurve* ZWidthBoundary::find(double rate_hz, std::string_view source,
                                        std::string_view hand) const {
  for (const ZWidthCurve& c : curves) {
    if (std::abs(c.rate_hz - rate_hz) <= 0.5 && c.source == source && c.hand == hand) return &c;
  }
  return nullptr;
}

namespace {

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

bool identifier(const std::string& s) {
  if (s.empty() || s.size() > 32) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_' ||
           ch == '.';
  });
}

std::string validateCurve(const ZWidthCurve& c, const std::string& at) {
  if (!std::isfinite(c.rate_hz) || c.rate_hz < 100.0 || c.rate_hz > 4000.0)
    return at + "/rate_hz: expected a number in [100, 4000] [Hz], got " + number(c.rate_hz);
  if (!identifier(c.source))
    return at +
           "/source: expected an estimator's name (1 to 32 of a-z, 0-9, '-', '_', '.'), got \"" +
           c.source + "\"";
  if (!identifier(c.hand))
    return at +
           "/hand: expected a hand condition such as \"released\" (1 to 32 of a-z, 0-9, '-', "
           "'_', '.'), got \"" +
           c.hand + "\"";
  if (c.points.empty() || c.points.size() > kMaxZWidthPoints)
    return at + "/points: expected 1 to " + std::to_string(kMaxZWidthPoints) + " points, got " +
           std::to_string(c.points.size());
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    const ZWidthPoint& p = c.points[i];
    const std::string pt = at + "/points/" + std::to_string(i);
    if (!std::isfinite(p.damping) || p.damping < 0.0 || p.damping > kZWidthMaxDamping)
      return pt + "/damping: expected a number in [0, 1000] [N·s/m], got " + number(p.damping);
    if (!std::isfinite(p.max_stiffness) || p.max_stiffness < 0.0 ||
        p.max_stiffness > kZWidthMaxStiffness)
      return pt + "/max_stiffness: expected a number in [0, 1e+06] [N/m], got " +
             number(p.max_stiffness);
    if (i > 0 && !(p.damping > c.points[i - 1].damping))
      return pt + "/damping: expected a damping larger than the point before's (" +
             number(c.points[i - 1].damping) + "), got " + number(p.damping);
  }
  return "";
}

// Interpolation on the segment [a, b] at damping B (a.damping <= B <= b.damping).
double interpolate(const ZWidthPoint& a, const ZWidthPoint& b, double B) {
  const double span = b.damping - a.damping;
  if (!(span > 0.0)) return std::min(a.max_stiffness, b.max_stiffness);
  if (a.damping > 0.0 && a.max_stiffness > 0.0 && b.max_stiffness > 0.0) {
    const double s = std::log(B / a.damping) / std::log(b.damping / a.damping);
    return a.max_stiffness * std::pow(b.max_stiffness / a.max_stiffness, s);
  }
  const double s = (B - a.damping) / span;
  return a.max_stiffness + s * (b.max_stiffness - a.max_stiffness);
}

bool insideRange(const std::vector<ZWidthPoint>& pts, double B) {
  return !pts.empty() && B >= pts.front().damping && B <= pts.back().damping;
}

double curveStiffness(const std::vector<ZWidthPoint>& pts, double B) {
  if (pts.empty()) return 0.0;
  if (B <= pts.front().damping) return pts.front().max_stiffness;
  if (B >= pts.back().damping) return pts.back().max_stiffness;
  const auto hi = std::upper_bound(pts.begin(), pts.end(), B,
                                   [](double d, const ZWidthPoint& p) { return d < p.damping; });
  return interpolate(*(hi - 1), *hi, B);
}

}  // namespace

std::string validate(const ZWidthBoundary& b) {
  if (!std::isfinite(b.margin) || !(b.margin > 0.0) || b.margin > 1.0)
    return "/margin: expected a number in (0, 1], got " + number(b.margin);
  if (b.curves.empty() || b.curves.size() > kMaxZWidthCurves)
    return "/boundaries: expected 1 to " + std::to_string(kMaxZWidthCurves) + " boundaries, got " +
           std::to_string(b.curves.size());
  for (std::size_t i = 0; i < b.curves.size(); ++i) {
    const std::string at = "/boundaries/" + std::to_string(i);
    const std::string e = validateCurve(b.curves[i], at);
    if (!e.empty()) return e;
    for (std::size_t j = 0; j < i; ++j) {
      const ZWidthCurve& o = b.curves[j];
      const ZWidthCurve& c = b.curves[i];
      if (std::abs(o.rate_hz - c.rate_hz) <= 0.5 && o.source == c.source && o.hand == c.hand)
        return at + ": expected one boundary per (rate_hz, source, hand), got a second for (" +
               number(c.rate_hz) + ", " + c.source + ", " + c.hand + ") after /boundaries/" +
               std::to_string(j);
    }
  }
  return "";
}

double boundaryStiffness(const ZWidthCurve& curve, double damping) noexcept {
  return curveStiffness(curve.points, damping);
}

double conservativeStiffness(double device_damping, double period, double delay_cycles,
                             double damping) noexcept {
  const double lag = (0.5 + delay_cycles) * period;
  if (!(lag > 0.0) || !(device_damping > damping)) return 0.0;
  return (device_damping - damping) / lag;
}

double allowedStiffness(const ZWidthLimit& limit, double damping) noexcept {
  if (!std::isfinite(damping) || damping < 0.0) return 0.0;
  const double fallback =
      conservativeStiffness(limit.device_damping, limit.period, limit.delay_cycles, damping);
  if (!limit.measured || limit.points.empty()) return fallback;
  const double measured = limit.margin * curveStiffness(limit.points, damping);
  return insideRange(limit.points, damping) ? measured : std::min(measured, fallback);
}

double allowedDamping(const ZWidthLimit& limit) noexcept {
  if (!limit.measured || limit.points.empty()) return std::max(0.0, limit.device_damping);
  double best = 0.0;
  for (const ZWidthPoint& p : limit.points) {
    if (p.max_stiffness > 0.0) best = p.damping;
  }
  return best;
}

ZWidthLimit zwidthLimit(const ZWidthBoundary& boundary, double rate_hz, std::string_view source,
                        double delay_cycles, double device_damping) {
  ZWidthLimit l;
  l.period = rate_hz > 0.0 ? 1.0 / rate_hz : 0.0;
  l.delay_cycles = delay_cycles;
  l.device_damping = device_damping;
  l.margin = boundary.margin;
  if (const ZWidthCurve* c = boundary.find(rate_hz, source, kHandReleased)) {
    l.measured = true;
    l.points = c->points;
    l.description = "measured: " + c->source + ", " + number(c->rate_hz) +
                    " Hz, hand released, margin " + number(boundary.margin);
  } else {
    l.description = "default: b > K (1/2 + " + number(delay_cycles) + ") T + B with the device's " +
                    "own damping b = " + number(device_damping) +
                    " N·s/m at the handle, hand released (no measured boundary for " +
                    std::string(source) + " at " + number(rate_hz) + " Hz)";
  }
  return l;
}

}  // namespace hapticon::core
