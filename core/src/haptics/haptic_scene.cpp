// SPDX-License-Identifier: MIT
#include "hapticon/core/haptics/haptic_scene.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace hapticon::core {

namespace {

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

bool finite(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

std::string vec(const Vec3& v) {
  return "[" + number(v.x()) + ", " + number(v.y()) + ", " + number(v.z()) + "]";
}

void checkRange(const std::string& key, double v, double lo, double hi, const char* unit) {
  if (!(std::isfinite(v) && v >= lo && v <= hi)) {
    throw SceneError(key, "expected a number from " + number(lo) + " to " + number(hi) + " [" +
                              unit + "], got " + number(v));
  }
}

void checkPoint(const std::string& key, const Vec3& p) {
  if (!finite(p) || p.cwiseAbs().maxCoeff() > kSceneMaxDistance) {
    throw SceneError(key, "expected 3 finite coordinates within +-" + number(kSceneMaxDistance) +
                              " [m], got " + vec(p));
  }
}

// A one-sided spring-damper along unit direction u at penetration d > 0.
double contactForce(double k, double b, double d, const Vec3& u, const Vec3& v) {
  const double f = k * d - b * u.dot(v);
  return f > 0.0 ? f : 0.0;
}

}  // namespace

SceneError::SceneError(std::string parameter, const std::string& message)
    : std::invalid_argument("scene: " + parameter + ": " + message),
      parameter_(std::move(parameter)),
      message_(message) {}

HapticScene HapticScene::shifted(const Vec3& by) const {
  HapticScene s = *this;
  s.wall.point += by;
  s.sphere.centre += by;
  s.spring.anchor += by;
  return s;
}

double SceneLimits::used(const HapticScene& s) const {
  const double per_k = (0.5 + kSceneDelayCycles) * period;
  double u = 0.0;
  if (s.wall.enabled) u += s.wall.stiffness * per_k + s.wall.damping;
  if (s.sphere.enabled) u += s.sphere.stiffness * per_k + s.sphere.damping;
  if (s.spring.enabled) u += s.spring.stiffness * per_k + s.spring.damping;
  return u;
}

SceneLimits sceneLimits(double rate_hz) {
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0)) {
    throw SceneError("rate", "expected a positive loop rate [Hz], got " + number(rate_hz));
  }
  SceneLimits l;
  l.rate_hz = rate_hz;
  l.period = 1.0 / rate_hz;
  l.budget = kHandleDamping;
  l.max_stiffness = l.budget / ((0.5 + kSceneDelayCycles) * l.period);
  l.max_damping = l.budget;
  return l;
}

void validate(const HapticScene& s, const SceneLimits& limits) {
  checkRange("max_force", s.max_force, 0.0, kSceneMaxForce, "N");
  if (!(s.max_force > 0.0)) {
    throw SceneError("max_force", "expected a positive force [N], got " + number(s.max_force));
  }
  const auto gains = [&](const std::string& el, double k, double b) {
    checkRange(el + ".stiffness", k, 0.0, limits.max_stiffness, "N/m");
    checkRange(el + ".damping", b, 0.0, limits.max_damping, "N*s/m");
  };
  checkPoint("wall.point", s.wall.point);
  // stableNorm: (1e308, 1e308, 0) is a direction like any other; norm() would overflow to inf.
  const double n = s.wall.normal.stableNorm();
  if (!finite(s.wall.normal) || !(n > 1e-9)) {
    throw SceneError("wall.normal",
                     "expected a non-zero finite direction, got " + vec(s.wall.normal));
  }
  gains("wall", s.wall.stiffness, s.wall.damping);
  checkPoint("sphere.centre", s.sphere.centre);
  checkRange("sphere.radius", s.sphere.radius, 1e-3, kSceneMaxRadius, "m");
  gains("sphere", s.sphere.stiffness, s.sphere.damping);
  checkPoint("spring.anchor", s.spring.anchor);
  gains("spring", s.spring.stiffness, s.spring.damping);
  const double used = limits.used(s);
  if (used > limits.budget * (1.0 + 1e-12)) {
    throw SceneError("passivity", "the enabled elements need sum(K*1.5*T + B) = " + number(used) +
                                      " N*s/m at " + number(limits.rate_hz) +
                                      " Hz, above the budget of " + number(limits.budget) +
                                      " N*s/m (lower a stiffness or a damping, or switch an "
                                      "element off; docs/haptics.md)");
  }
}

Vec6 wrench(const HapticScene& s, const Vec3& p, const Vec3& v, SceneContact* contact) {
  SceneContact c;
  Vec3 f = Vec3::Zero();
  if (s.wall.enabled) {
    const double nn = s.wall.normal.stableNorm();  // no overflow for huge components
    if (nn > 1e-9 && std::isfinite(nn)) {
      const Vec3 n = s.wall.normal / nn;
      const double d = -n.dot(p - s.wall.point);
      if (d > 0.0) {
        c.wall = true;
        c.wall_penetration = d;
        f += contactForce(s.wall.stiffness, s.wall.damping, d, n, v) * n;
      }
    }
  }
  if (s.sphere.enabled) {
    const Vec3 r = p - s.sphere.centre;
    const double dist = r.norm();
    const double d = s.sphere.radius - dist;
    if (d > 0.0 && dist > 1e-12) {  // at the very centre the direction is undefined: no force
      const Vec3 u = r / dist;
      c.sphere = true;
      c.sphere_penetration = d;
      f += contactForce(s.sphere.stiffness, s.sphere.damping, d, u, v) * u;
    } else if (d > 0.0) {
      c.sphere = true;
      c.sphere_penetration = d;
    }
  }
  if (s.spring.enabled) {
    const Vec3 e = p - s.spring.anchor;
    c.spring_stretch = e.norm();
    f += -s.spring.stiffness * e - s.spring.damping * v;
  }
  const double mag = f.norm();
  if (!std::isfinite(mag)) {
    f.setZero();
  } else if (mag > s.max_force && s.max_force > 0.0) {
    f *= s.max_force / mag;
    c.clamped = true;
  }
  if (contact != nullptr) *contact = c;
  Vec6 w = Vec6::Zero();
  w.head<3>() = f;
  return w;
}

}  // namespace hapticon::core
