// SPDX-License-Identifier: MIT
// As-built units (as_built.hpp).

#include "hapticon/core/simulation/as_built.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

namespace hapticon::core {

DeviceModel makeAsBuiltUnit(const DeviceModel& nominal, std::uint64_t seed,
                            const AsBuiltSpread& spread) {
  DeviceModel m = nominal;
  std::mt19937_64 rng(seed * 0x2545F4914F6CDD1DULL + 0xA5B1ULL);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  for (int i = 0; i < kAllJoints; ++i)
    m.encoders.zero_offset(i) = degToRad(uniform(-spread.offset_deg, spread.offset_deg));
  auto scale = [&](double& mass) { mass *= uniform(1.0 - spread.mass, 1.0 + spread.mass); };
  scale(m.inertia.upper_arm_mass);
  scale(m.inertia.forearm_mass);
  scale(m.inertia.platform_mass);
  for (WristBody& b : m.inertia.wrist) {
    scale(b.mass);
    for (int k = 0; k < 3; ++k)
      b.com(k) += uniform(-spread.com_mm, spread.com_mm) * 1e-3;
  }
  // Tilt: a rotation by an angle up to tilt_deg about a random axis perpendicular to g.
  const Vec3 n = nominal.gravity.g.normalized();
  const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const double azimuth = uniform(0.0, 2.0 * kPi);
  const Vec3 axis = std::cos(azimuth) * e1 + std::sin(azimuth) * e2;
  const double tilt = degToRad(uniform(0.0, spread.tilt_deg));
  m.gravity.g = Eigen::AngleAxisd(tilt, axis) * nominal.gravity.g;
  if (spread.friction) {
    for (int i = 0; i < kAllJoints; ++i) {
      const double limit = nominal.motors.torque_limit(i);
      m.friction.viscous(i) = uniform(0.001, 0.005) * limit;  // [N·m·s/rad]
      m.friction.coulomb(i) = uniform(0.002, 0.008) * limit;  // [N·m]
    }
  }
  m.name = nominal.name + " (as-built unit, seed " + std::to_string(seed) + ")";
  m.source.clear();
  return m;
}

}  // namespace hapticon::core
