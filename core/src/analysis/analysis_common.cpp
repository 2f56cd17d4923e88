// SPDX-License-Identifier: MIT
// Pieces shared by the analyses: seeding, histograms, voxel sets, bounds, the required region and
// its coverage, and the fast delta kinematics of the workspace loop.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "analysis/analysis_detail.hpp"
#include "hapticon/core/analysis/analysis.hpp"

namespace hapticon::core {

std::uint64_t splitMix64(std::uint64_t seed, std::uint64_t block) {
  // Two rounds of SplitMix64 (Steele, Lea, Flood 2014): one for the seed, one for the block.
  auto mix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  };
  return mix(mix(seed) ^ block);
}

void Histogram::add(double v) {
  if (counts.empty()) return;
  if (v < lo) {
    ++underflow;
    return;
  }
  const double t = (v - lo) / (hi - lo) * double(counts.size());
  if (!(t < double(counts.size()))) {
    ++overflow;
    return;
  }
  ++counts[std::size_t(t)];
}

// ---------------------------------------------------------------------------------------------

VoxelSet::VoxelSet(const Box3& bounds, double voxel) {
  detail::requirePositive(voxel, "voxel", "m");
  if (bounds.empty()) throw std::invalid_argument("VoxelSet: empty bounds");
  voxel_ = voxel;
  inv_voxel_ = 1.0 / voxel;
  // The grid starts on a multiple of the voxel, so that sets built over different boxes agree.
  const Vec3 lo = (bounds.min * inv_voxel_).array().floor() * voxel;
  origin_ = lo;
  const Vec3 n = ((bounds.max - lo) * inv_voxel_).array().floor() + 1.0;
  const double cells = n.x() * n.y() * n.z();
  if (!(cells <= double(kMaxCells))) {
    throw std::invalid_argument("voxel: " + std::to_string(voxel * 1e3) + " mm needs " +
                                std::to_string(cells) + " cells over the bounds, more than " +
                                std::to_string(kMaxCells) + ": use a coarser voxel");
  }
  nx_ = std::int64_t(n.x());
  ny_ = std::int64_t(n.y());
  nz_ = std::int64_t(n.z());
  bits_.assign(std::size_t((nx_ * ny_ * nz_ + 63) / 64), 0);
}

Vec3 VoxelSet::centre(std::int64_t idx) const {
  const std::int64_t ix = idx % nx_;
  const std::int64_t iy = (idx / nx_) % ny_;
  const std::int64_t iz = idx / (nx_ * ny_);
  return origin_ + voxel_ * Vec3(double(ix) + 0.5, double(iy) + 0.5, double(iz) + 0.5);
}

void VoxelSet::merge(const VoxelSet& o) {
  if (o.bits_.size() != bits_.size() || o.voxel_ != voxel_ || o.origin_ != origin_) {
    throw std::invalid_argument("VoxelSet::merge: the sets have different grids");
  }
  for (std::size_t i = 0; i < bits_.size(); ++i)
    bits_[i] |= o.bits_[i];
  outside_ += o.outside_;
}

std::uint64_t VoxelSet::count() const {
  std::uint64_t c = 0;
  for (std::uint64_t w : bits_)
    c += std::uint64_t(std::popcount(w));
  return c;
}

// ---------------------------------------------------------------------------------------------

Box3 platformBounds(const DeviceModel& m) {
  const double reach = m.delta.upper_arm + m.delta.forearm;
  const double off = m.delta.base_radius - m.delta.platform_radius;
  Box3 b;
  b.min = Vec3::Constant(-1e300);
  b.max = Vec3::Constant(1e300);
  for (int i = 0; i < 3; ++i) {
    const Vec3 c = off * m.armDirection(i);
    b.min = b.min.cwiseMax(c - Vec3::Constant(reach));
    b.max = b.max.cwiseMin(c + Vec3::Constant(reach));
  }
  return b;
}

Box3 handleBounds(const DeviceModel& m) {
  Box3 b = platformBounds(m);
  const double r = m.wrist.t5.norm() + m.wrist.t6.norm() + m.wrist.th.norm();
  b.min.array() -= r;
  b.max.array() += r;
  return b;
}

// ---------------------------------------------------------------------------------------------

bool RequiredWorkspace::contains(const Vec3& a, const Vec3& x) const {
  const Vec3 d = x - a;
  const double r2 = d.squaredNorm();
  if (r2 > radius * radius) return false;
  if (shape == RegionShape::Cap) return d.z() >= radius - height;
  // Sector: within the cone of half-angle alpha, cos alpha = (radius - height) / radius.
  return d.z() >= (radius - height) / radius * std::sqrt(r2);
}

double RequiredWorkspace::volume() const {
  if (shape == RegionShape::Cap) return kPi * height * height * (3.0 * radius - height) / 3.0;
  return 2.0 / 3.0 * kPi * radius * radius * height;
}

namespace {

void checkRegion(const RequiredWorkspace& r) {
  detail::requirePositive(r.radius, "required workspace radius", "m");
  detail::requirePositive(r.height, "required workspace height", "m");
  const double hmax = r.shape == RegionShape::Cap ? 2.0 * r.radius : r.radius;
  if (r.height > hmax) {
    throw std::invalid_argument("required workspace height: " + std::to_string(r.height) +
                                " m exceeds " + std::to_string(hmax) +
                                " m (a sector's cap is at most its radius high, a cap at most "
                                "the diameter)");
  }
  if (!std::isfinite(r.apex_z)) throw std::invalid_argument("required workspace apex: not finite");
}

// Lattice points (spacing = voxel, offset half a voxel) inside the region with apex at the origin.
std::vector<Vec3> regionLattice(const RequiredWorkspace& r, double step) {
  std::vector<Vec3> pts;
  const auto n = std::int64_t(std::ceil(r.radius / step));
  const double zlo = r.shape == RegionShape::Cap ? r.radius - r.height : 0.0;
  for (std::int64_t iz = -n; iz < n; ++iz) {
    const double z = (double(iz) + 0.5) * step;
    if (z < zlo - step) continue;
    for (std::int64_t iy = -n; iy < n; ++iy) {
      for (std::int64_t ix = -n; ix < n; ++ix) {
        const Vec3 p((double(ix) + 0.5) * step, (double(iy) + 0.5) * step, z);
        if (r.contains(Vec3::Zero(), p)) pts.push_back(p);
      }
    }
  }
  return pts;
}

Coverage coverageWith(const VoxelSet& reach, const RequiredWorkspace& region,
                      const std::vector<Vec3>& lattice, double apex_z, bool with_outside) {
  Coverage c;
  c.apex_z = apex_z;
  c.region_volume = region.volume();
  c.region_points = lattice.size();
  const Vec3 a = region.apex(apex_z);
  for (const Vec3& p : lattice)
    c.covered_points += reach.contains(p + a) ? 1 : 0;
  c.fraction = c.region_points ? double(c.covered_points) / double(c.region_points) : 0.0;
  if (with_outside) {
    std::uint64_t outside = 0;
    reach.forEach([&](std::int64_t i) {
      if (!region.contains(a, reach.centre(i))) ++outside;
    });
    c.reachable_outside = double(outside) * std::pow(reach.voxel(), 3);
  }
  return c;
}

}  // namespace

Coverage coverageAt(const VoxelSet& reach, const RequiredWorkspace& region, double apex_z) {
  checkRegion(region);
  return coverageWith(reach, region, regionLattice(region, reach.voxel()), apex_z, true);
}

Coverage bestCoverage(const VoxelSet& reach, const RequiredWorkspace& region) {
  checkRegion(region);
  if (!region.fit_apex) return coverageAt(reach, region, region.apex_z);
  const std::vector<Vec3> lattice = regionLattice(region, reach.voxel());
  // Candidate apex heights: every voxel step for which the region meets the occupied z range.
  const double step = reach.voxel();
  std::int64_t first = -1, last = -1;
  reach.forEach([&](std::int64_t i) {
    if (first < 0) first = i;
    last = i;
  });
  if (first < 0) return coverageWith(reach, region, lattice, region.apex_z, true);
  const double z_occ0 = reach.centre(first).z(), z_occ1 = reach.centre(last).z();
  const double local_zmin = region.shape == RegionShape::Cap ? region.radius - region.height : 0.0;
  const double zlo = std::floor((z_occ0 - region.radius) / step) * step;
  const double zhi = z_occ1 - local_zmin + step;
  double best_z = zlo;
  std::uint64_t best = 0;
  bool any = false;
  const auto candidates = std::int64_t(std::floor((zhi - zlo) / step)) + 1;
  for (std::int64_t k = 0; k < candidates; ++k) {
    const double z = zlo + double(k) * step;
    const Coverage c = coverageWith(reach, region, lattice, z, false);
    if (!any || c.covered_points > best) {
      best = c.covered_points;
      best_z = z;
      any = true;
    }
  }
  return coverageWith(reach, region, lattice, best_z, true);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

FastKinematics::FastKinematics(const DeviceModel& m)
    : R(m.delta.base_radius),
      r(m.delta.platform_radius),
      l(m.delta.upper_arm),
      L(m.delta.forearm),
      t5(m.wrist.t5),
      t6(m.wrist.t6),
      th(m.wrist.th) {
  for (int i = 0; i < 3; ++i)
    u[i] = m.armDirection(i);
}

KinStatus FastKinematics::delta(const Vec3& theta, Vec3& p, double& cond) const {
  Vec3 e[3], dd[3], c[3];
  for (int i = 0; i < 3; ++i) {
    const double co = std::cos(theta[i]), si = std::sin(theta[i]);
    const Vec3 d(co * u[i].x(), co * u[i].y(), si);
    dd[i] = Vec3(-si * u[i].x(), -si * u[i].y(), co);
    e[i] = R * u[i] + l * d;
    c[i] = e[i] - r * u[i];
  }
  // Three spheres of radius L about c[0..2]: the intersection with the larger z.
  const Vec3 d01 = c[1] - c[0];
  const double d = d01.norm();
  if (!(d > 1e-12)) return KinStatus::NoIntersection;
  const Vec3 ex = d01 / d;
  const Vec3 d02 = c[2] - c[0];
  const double i = ex.dot(d02);
  const Vec3 eyv = d02 - i * ex;
  const double j = eyv.norm();
  if (!(j > 1e-12)) return KinStatus::NoIntersection;
  const Vec3 ey = eyv / j;
  const Vec3 ez = ex.cross(ey);
  const double x = 0.5 * d;
  const double y = (i * i + j * j - 2.0 * i * x) / (2.0 * j);
  const double z2 = L * L - x * x - y * y;
  if (!(z2 >= 0.0)) return KinStatus::NoIntersection;
  const double z = std::sqrt(z2);
  const Vec3 base = c[0] + x * ex + y * ey;
  p = base + (ez.z() >= 0.0 ? z : -z) * ez;
  // J_x rows s_i = C_i - E_i = p - c_i; J_theta,i = l s_i . d_i'; J_d = J_x^-1 diag(J_theta).
  // cond(J_d) = cond(J_d^-1) = cond(M), M = diag(1/J_theta) J_x, so no inverse is needed: the
  // eigenvalues of M M^T (entries s_a . s_b / (J_theta,a J_theta,b)) give it.
  Vec3 s[3];
  Vec3 jt;
  for (int k = 0; k < 3; ++k) {
    s[k] = p - c[k];
    jt[k] = l * s[k].dot(dd[k]);
  }
  if (!(jt.cwiseAbs().minCoeff() > 1e-9 * l * L)) return KinStatus::Singular;
  const double det = s[0].dot(s[1].cross(s[2]));  // det J_x
  if (!(std::abs(det) > 1e-12 * L * L * L)) return KinStatus::Singular;
  Mat3 mmt;
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b)
      mmt(a, b) = mmt(b, a) = s[a].dot(s[b]) / (jt[a] * jt[b]);
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(mmt, Eigen::EigenvaluesOnly);
  const Vec3 ev = eig.eigenvalues();  // ascending
  cond = ev[0] > 0.0 ? std::sqrt(ev[2] / ev[0]) : std::numeric_limits<double>::infinity();
  return KinStatus::Ok;
}

Vec3 FastKinematics::handleOffset(const Vec3& w) const {
  // Rz(q4) (t5 + Ry(q5) (t6 + Rx(q6) th)).
  const double c4 = std::cos(w[0]), s4 = std::sin(w[0]);
  const double c5 = std::cos(w[1]), s5 = std::sin(w[1]);
  const double c6 = std::cos(w[2]), s6 = std::sin(w[2]);
  const Vec3 a(th.x(), c6 * th.y() - s6 * th.z(), s6 * th.y() + c6 * th.z());
  const Vec3 b0 = t6 + a;
  const Vec3 b(c5 * b0.x() + s5 * b0.z(), b0.y(), -s5 * b0.x() + c5 * b0.z());
  const Vec3 c0 = t5 + b;
  return Vec3(c4 * c0.x() - s4 * c0.y(), s4 * c0.x() + c4 * c0.y(), c0.z());
}

}  // namespace detail

}  // namespace hapticon::core
