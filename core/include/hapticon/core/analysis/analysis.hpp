// SPDX-License-Identifier: MIT
#pragma once
// Design-verification analyses of the paper's section 2 (figures 3-5, Table 1): the workspace
// Monte Carlo, the encoder-accuracy Monte Carlo and the gravity-compensation spring fit.
// Units are SI (m, rad, N·m) in the base frame of docs/device-model.md; docs/analysis-results.md
// states every modelling choice (the reading of the required workspace in particular).
//
// Threads: runWorkspace / runAccuracy / runSprings are called from one caller thread (the CLI,
// a test, or a UI worker thread; never the GUI thread, they block until done). Each starts
// `threads` std::threads and joins them before it returns. While a run is in progress, any other
// thread may set AnalysisControl::cancel and read AnalysisControl::done / total (atomics). The
// optional AnalysisControl::on_progress callback is called from the worker threads, serialised
// (never two at once), after every block of samples: keep it short and thread-safe (e.g. post a
// queued signal). The results are plain values owned by the caller.
//
// Determinism: the samples are split into fixed blocks of kAnalysisBlock samples; block b draws
// from its own std::mt19937_64 seeded with splitMix64(seed, b). Every reduction is either exact
// (counts, min, max, bit sets, fixed-point sums) or done in block order, so a result depends on
// (model, settings, seed) only, never on the number of threads.

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

// Samples per block (the unit of work, of seeding and of progress).
inline constexpr std::uint64_t kAnalysisBlock = 8192;

// Shared between the caller and the workers of one run (see the thread note at the top).
struct AnalysisControl {
  std::atomic<bool> cancel{false};      // set by anyone: the run stops after the current blocks
  std::atomic<std::uint64_t> done{0};   // samples evaluated so far (written by the workers)
  std::atomic<std::uint64_t> total{0};  // samples the run will evaluate (set at its start)
  std::function<void(std::uint64_t done, std::uint64_t total)> on_progress;  // optional
};

// Seed of block `block` of a run seeded with `seed` (SplitMix64 of both).
std::uint64_t splitMix64(std::uint64_t seed, std::uint64_t block);

// Axis-aligned box [m]; empty when min > max.
struct Box3 {
  Vec3 min = Vec3::Constant(1e300);
  Vec3 max = Vec3::Constant(-1e300);
  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Box3& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
};

// Counts of values in `counts.size()` equal bins over [lo, hi); values >= hi are counted in
// `overflow` (and values < lo in `underflow`).
struct Histogram {
  double lo = 0.0;
  double hi = 1.0;
  std::vector<std::uint64_t> counts;
  std::uint64_t underflow = 0;
  std::uint64_t overflow = 0;
  double binWidth() const { return counts.empty() ? 0.0 : (hi - lo) / double(counts.size()); }
  void add(double v);
};

// A set of occupied cubic voxels of edge `voxel` [m] over a fixed box (a dense bit set, so that
// insertion allocates nothing and merging is an exact OR). Points outside the box are ignored
// and counted. Used for the workspace volume and the coverage test.
class VoxelSet {
 public:
  VoxelSet() = default;
  // Throws std::invalid_argument for voxel <= 0, an empty box, or more than kMaxCells cells.
  VoxelSet(const Box3& bounds, double voxel);
  static constexpr std::uint64_t kMaxCells = std::uint64_t(1) << 33;

  // insert, contains and index run per sample: defined inline below.
  void insert(const Vec3& p);
  bool contains(const Vec3& p) const;
  void merge(const VoxelSet& other);  // same bounds and voxel
  std::uint64_t count() const;        // occupied voxels
  double volume() const { return double(count()) * voxel_ * voxel_ * voxel_; }  // [m³]
  double voxel() const { return voxel_; }
  const Vec3& origin() const { return origin_; }
  std::uint64_t outside() const { return outside_; }
  std::array<std::int64_t, 3> dims() const { return {nx_, ny_, nz_}; }
  // Index of the voxel holding p, or -1 outside the box.
  std::int64_t index(const Vec3& p) const;
  // Centre of voxel `index` [m].
  Vec3 centre(std::int64_t index) const;
  // Calls f(index) for every occupied voxel, in increasing index order (z-major).
  template <typename F>
  void forEach(F&& f) const {
    for (std::size_t w = 0; w < bits_.size(); ++w) {
      for (std::uint64_t b = bits_[w]; b != 0; b &= b - 1) {
        f(std::int64_t(w * 64 + std::size_t(std::countr_zero(b))));
      }
    }
  }
  bool test(std::int64_t index) const {
    return (bits_[std::size_t(index) >> 6] >> (index & 63)) & 1U;
  }

 private:
  Vec3 origin_ = Vec3::Zero();
  double voxel_ = 0.0;
  double inv_voxel_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint64_t> bits_;
  std::uint64_t outside_ = 0;
};

inline std::int64_t VoxelSet::index(const Vec3& p) const {
  const double fx = (p.x() - origin_.x()) * inv_voxel_;
  const double fy = (p.y() - origin_.y()) * inv_voxel_;
  const double fz = (p.z() - origin_.z()) * inv_voxel_;
  if (!(fx >= 0.0 && fy >= 0.0 && fz >= 0.0)) return -1;
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy), iz = std::int64_t(fz);
  if (ix >= nx_ || iy >= ny_ || iz >= nz_) return -1;
  return (iz * ny_ + iy) * nx_ + ix;
}

inline void VoxelSet::insert(const Vec3& p) {
  const std::int64_t i = index(p);
  if (i < 0) {
    ++outside_;
    return;
  }
  bits_[std::size_t(i) >> 6] |= std::uint64_t(1) << (i & 63);
}

inline bool VoxelSet::contains(const Vec3& p) const {
  const std::int64_t i = index(p);
  return i >= 0 && test(i);
}

// A priori bounds [m] of every platform position the delta can close (intersection of the three
// balls |p - (R - r) u_i| <= l + L), and of every handle position (plus |t5| + |t6| + |t_h|).
Box3 platformBounds(const DeviceModel& m);
Box3 handleBounds(const DeviceModel& m);

// ---------------------------------------------------------------------------------------------
// Required workspace (paper: "the spherical sector of 280 mm in radius and the height of 130").
// Read as the textbook spherical sector of a ball of radius `radius` whose cap has height
// `height` (a cone of half-angle acos((radius - height) / radius) with its apex at the ball's
// centre, plus the cap), or, with shape Cap, the cap (spherical segment) alone. Its axis is the
// base +z axis (the delta's symmetry axis, toward the operator) and the cap faces +z, the way the
// delta's own reach (a sphere about the base) bounds its workspace. The paper gives no placement:
// with fit_apex the apex (the ball's centre) is placed on the z axis where the coverage is
// greatest (searched in steps of one voxel), otherwise at z = apex_z.
enum class RegionShape { Sector, Cap };
struct RequiredWorkspace {
  RegionShape shape = RegionShape::Sector;
  double radius = 0.280;  // ball radius [m]
  double height = 0.130;  // cap height [m], 0 < height <= radius (sector), <= 2 radius (cap)
  bool fit_apex = true;
  double apex_z = 0.0;  // [m], base frame, used when !fit_apex
  Vec3 apex(double z) const { return Vec3(0.0, 0.0, z); }
  bool contains(const Vec3& apex_point, const Vec3& x) const;
  double volume() const;  // closed form [m³]
};

struct Coverage {
  double apex_z = 0.0;               // placement used [m]
  double region_volume = 0.0;        // closed form [m³]
  std::uint64_t region_points = 0;   // grid points (voxel centres) inside the region
  std::uint64_t covered_points = 0;  // of them, inside a reachable voxel
  double fraction = 0.0;             // covered_points / region_points
  double reachable_outside = 0.0;    // reachable voxel volume outside the region [m³]
};
// Coverage of `region` by the voxel set at a given apex height, and the best apex on a search.
Coverage coverageAt(const VoxelSet& reach, const RequiredWorkspace& region, double apex_z);
Coverage bestCoverage(const VoxelSet& reach, const RequiredWorkspace& region);

// ---------------------------------------------------------------------------------------------
// Workspace Monte Carlo.
enum class WorkspaceMode {
  Joint,  // q uniform over the joint-limit box (joints 1-6)
  Grid,   // platform points at the centres of the volume voxels over platformBounds, IK, kept
          // when the angles are within the limits; the wrist q4-q6 drawn uniformly in its limits
};

// ---------------------------------------------------------------------------------------------
// Reachable volume by hit-or-miss: points drawn uniformly in a box that bounds the reachable set,
// each classified exactly (detail::ReachClassifier), so that the volume box_volume * hits / points
// is an unbiased estimate whatever the point count, with the binomial standard error.
struct Estimate {
  double value = 0.0;
  double std_error = 0.0;  // one standard deviation of the estimate (same unit as value)
};

// The same estimate from the first half of the points (N/2) against all of them (N). The halves
// are nested, so var(half - full) = var(half) - var(full); z is |full - half| over its square
// root, and consistent says z <= 3 (the estimate has converged to within its stated error).
struct ConvergenceCheck {
  Estimate half;
  Estimate full;
  double z = 0.0;
  bool consistent = false;
};
ConvergenceCheck convergenceCheck(const Estimate& half, const Estimate& full);

// Volume fraction hits / points of a box of volume box_volume as an Estimate [m³].
Estimate hitOrMissVolume(std::uint64_t hits, std::uint64_t points, double box_volume);

struct ReachEstimate {
  std::uint64_t points = 0;  // drawn uniformly in the box (0: not run, e.g. cancelled)
  std::uint64_t hits = 0;    // of them reachable
  double box_volume = 0.0;   // [m³]
  Estimate volume;           // reachable volume [m³]
  ConvergenceCheck volume_check;
  // The required workspace at the placement of CloudStats::coverage (apex_z there).
  double region_volume = 0.0;  // closed form [m³]
  Estimate coverage;           // reachable part of the region / its volume (a fraction)
  ConvergenceCheck coverage_check;
  Estimate outside;  // reachable volume outside the region [m³]
  double seconds = 0.0;
};

struct WorkspaceSettings {
  WorkspaceMode mode = WorkspaceMode::Joint;
  std::uint64_t samples =
      1'000'000;  // Joint: draws. Grid: ignored (the result holds the grid size)
  std::uint64_t seed = 1;
  unsigned threads = 0;            // 0 = std::thread::hardware_concurrency()
  double cond_max = 10.0;          // keep cond(J_d) <= cond_max (2-norm condition number)
  double voxel = 0.005;            // volume voxel edge [m]
  double orientation_cell = 0.02;  // cell edge of the orientation-range map [m]
  std::size_t keep = 100'000;      // at most this many valid samples kept for views
  RequiredWorkspace required;
  // Hit-or-miss points per reachable set (platform, handle) for the volume and the coverage.
  std::uint64_t reach_points = 400'000;
  // Largest step of the wrist grid the handle classifier searches [rad] (per wrist joint the
  // handle point depends on; coarsened when the grid would exceed 4096 wrist poses).
  double wrist_step = 2.0 * kPi / 180.0;
};

struct WorkspaceSample {
  Vec6 q = Vec6::Zero();         // [rad]
  Vec3 platform = Vec3::Zero();  // [m]
  Vec3 handle = Vec3::Zero();    // [m]
  double cond = 0.0;             // cond(J_d)
};

struct CloudStats {
  Box3 bbox;                 // over all valid samples [m]
  std::uint64_t voxels = 0;  // voxels touched by the samples (for views: it grows with the count)
  // Placement of the required workspace: the lattice coverage of the voxel centres classified
  // reachable (platform; the handle's from those centres swept by the wrist grid), a set that
  // does not depend on the sample count, at its best apex (or the fixed one).
  Coverage coverage;
  ReachEstimate reach;  // volume and coverage by hit-or-miss, with their standard errors
};

// Reachable wrist angles in one cell of the handle position (only cells with samples).
struct OrientationCell {
  Vec3 centre = Vec3::Zero();  // [m]
  std::uint64_t count = 0;
  Vec3 min_angle = Vec3::Zero();  // min of q4, q5, q6 [rad]
  Vec3 max_angle = Vec3::Zero();  // max of q4, q5, q6 [rad]
  // Smallest of the three ranges (max - min) [rad]: the rotation about every wrist axis that is
  // reachable at this position.
  double minRange() const { return (max_angle - min_angle).minCoeff(); }
};

struct WorkspaceResult {
  WorkspaceSettings settings;  // as run: threads resolved, samples = grid size in Grid mode
  std::uint64_t samples = 0;   // evaluated (less than requested when cancelled)
  std::uint64_t valid = 0;
  std::uint64_t rejected_closure = 0;   // the delta does not close (or IK unreachable, Grid)
  std::uint64_t rejected_limits = 0;    // Grid: IK angles outside the joint limits
  std::uint64_t rejected_singular = 0;  // cond(J_d) > cond_max or J singular
  bool cancelled = false;
  double seconds = 0.0;       // whole run [s]
  double loop_seconds = 0.0;  // the Monte Carlo loop alone (throughput = samples / loop_seconds)
  // CPU time the worker threads spent in that loop, summed [s]; samples / loop_cpu_seconds is
  // the rate per core actually obtained, whatever else the machine runs.
  double loop_cpu_seconds = 0.0;
  CloudStats platform;
  CloudStats handle;
  double wrist_step = 0.0;                   // the handle classifier's wrist grid step [rad]
  std::size_t wrist_poses = 0;               // and its pose count
  std::vector<OrientationCell> orientation;  // handle-position cells, z-major order
  Histogram cond_histogram;                  // cond(J_d) of the valid samples over [1, cond_max)
  std::vector<WorkspaceSample> kept;         // evenly strided subset, in sample order
};

// Throws std::invalid_argument naming the bad setting.
WorkspaceResult runWorkspace(const DeviceModel& m, const WorkspaceSettings& s,
                             AnalysisControl* control = nullptr);

// ---------------------------------------------------------------------------------------------
// Accuracy Monte Carlo: at every pose (q uniform over the joint box, kept when the delta closes
// and cond(J_d) <= cond_max) the joint readings are off by dq, |dq_i| <= encoder_error; the error
// is propagated through the full forward kinematics (handleForward(q + dq) - handleForward(q)).
enum class ErrorMode {
  Uniform,  // dq_i uniform in [-e, e], `perturbations` draws per pose
  Corners,  // all 64 sign combinations dq_i = ±e; the pose's worst case of each quantity
};

struct AccuracySettings {
  ErrorMode mode = ErrorMode::Uniform;
  std::uint64_t samples = 200'000;                      // poses
  std::uint64_t perturbations = 1;                      // Uniform: error draws per pose
  double encoder_error = 150.0 / 3600.0 * kPi / 180.0;  // bound e per joint [rad] (150")
  std::uint64_t seed = 1;
  unsigned threads = 0;
  double cond_max = 10.0;
  double map_cell = 0.01;  // error-map bin edge [m]
  std::size_t histogram_bins = 60;
  std::size_t keep = 100'000;
};

// Statistics of |e_x|, |e_y|, |e_z| and of |e| over all (pose, perturbation) pairs [m].
struct ErrorStats {
  Vec3 max_abs = Vec3::Zero();
  Vec3 mean_abs = Vec3::Zero();
  Vec3 std_abs = Vec3::Zero();
  double norm_max = 0.0;
  double norm_mean = 0.0;
  double norm_std = 0.0;
};
struct ScalarStats {
  double max = 0.0;
  double mean = 0.0;
  double std = 0.0;
};

// Mean and max of the error norm binned by position in one coordinate plane (figure 4).
// Cell (iu, iv) covers [u0 + iu cell, u0 + (iu+1) cell) x [v0 + iv cell, ...); row-major
// index iv * nu + iu; empty cells have count 0 and mean 0.
struct ErrorMap {
  int axis_u = 0, axis_v = 1;              // 0 = x, 1 = y, 2 = z
  double u0 = 0.0, v0 = 0.0, cell = 0.01;  // [m]
  int nu = 0, nv = 0;
  std::vector<std::uint64_t> count;
  std::vector<double> mean_norm;  // [m]
  std::vector<double> max_norm;   // [m]
};

struct AccuracySample {
  Vec6 q = Vec6::Zero();
  Vec3 platform = Vec3::Zero();        // nominal [m]
  Vec3 handle = Vec3::Zero();          // nominal [m]
  Vec3 platform_error = Vec3::Zero();  // [m] (Corners: per-axis worst |e|, signed as found)
  Vec3 handle_error = Vec3::Zero();    // [m]
  double orientation_error = 0.0;      // angle of R_nom^T R_err [rad]
};

struct AccuracyResult {
  AccuracySettings settings;
  std::uint64_t samples = 0;               // poses evaluated
  std::uint64_t valid = 0;                 // poses kept (closing, non-singular)
  std::uint64_t rejected = 0;              // poses that do not close or are near-singular
  std::uint64_t failed_perturbations = 0;  // perturbed readings whose FK fails (skipped)
  bool cancelled = false;
  double seconds = 0.0;
  double loop_seconds = 0.0;      // the Monte Carlo loop alone [s]
  double loop_cpu_seconds = 0.0;  // CPU time of the worker threads in that loop, summed [s]
  ErrorStats platform;
  ErrorStats handle;
  ScalarStats orientation;                     // [rad]
  std::array<ErrorMap, 3> platform_maps;       // planes XY, XZ, YZ (by nominal platform position)
  std::array<ErrorMap, 3> handle_maps;         // planes XY, XZ, YZ (by nominal handle position)
  std::array<Histogram, 3> platform_abs_hist;  // |e_x|, |e_y|, |e_z| [m] (figure 5)
  Histogram platform_norm_hist;                // |e| [m]
  std::array<Histogram, 3> handle_abs_hist;
  Histogram handle_norm_hist;
  Histogram orientation_hist;  // [rad]
  std::vector<AccuracySample> kept;
};

AccuracyResult runAccuracy(const DeviceModel& m, const AccuracySettings& s,
                           AnalysisControl* control = nullptr);

// ---------------------------------------------------------------------------------------------
// Gravity-compensation springs (joints 1-3): tau_s,i = -k_i (theta_i - theta_0,i). At the set
// position q* the springs balance gravity exactly, tau_s(q*) = G(q*), which fixes
// theta_0,i = theta*_i + G_i(q*) / k_i; the residual the motors carry is then
//   r_i(q) = G_i(q) - tau_s,i(q) = (G_i(q) - G_i(q*)) + k_i (theta_i - theta*_i),
// linear in k_i and separate per joint, so the least-squares k over the workspace samples is
//   k_i = -sum (G_i(q) - G_i(q*)) (theta_i - theta*_i) / sum (theta_i - theta*_i)².
// A torsion spring has k_i > 0, and its rest angle theta_0,i = theta*_i + G_i(q*) / k_i must stay
// in [-pi, pi] (the description format stores it as a joint angle) with a wind-up |theta*_i -
// theta_0,i| of at most max_windup: so k_i >= k_min,i = |G_i(q*)| / w_i, w_i the smaller of
// max_windup and the room from theta*_i to -pi or pi on the side of sign G_i(q*). The cost is a
// convex quadratic in each k_i, so the constrained optimum is max(k_i, k_min,i); at_bound[i] says
// the bound is active (the unconstrained optimum would need a softer, or negative, spring:
// gravity's torque then grows, not falls, away from the set position, and the best a spring can
// do is a nearly constant torque G_i(q*)).
struct SpringSettings {
  Vec3 set_position = Vec3::Zero();  // theta* of joints 1-3 [rad]
  Vec3 set_wrist = Vec3::Zero();     // q4-q6 at the set position [rad]
  double max_windup = kPi;           // largest |theta*_i - theta_0,i| [rad]
  std::uint64_t samples = 50'000;
  std::uint64_t seed = 1;
  unsigned threads = 0;
  double cond_max = 10.0;
  std::size_t keep = 100'000;
};

struct SpringSample {
  Vec6 q = Vec6::Zero();
  Vec3 platform = Vec3::Zero();  // [m]
  Vec3 gravity = Vec3::Zero();   // G_1..3(q) [N·m]
  Vec3 residual = Vec3::Zero();  // G - tau_s with the fitted springs [N·m]
};

struct SpringResult {
  SpringSettings settings;
  std::uint64_t samples = 0;
  std::uint64_t valid = 0;
  bool cancelled = false;
  double seconds = 0.0;
  Vec3 gravity_at_set = Vec3::Zero();  // G_1..3(q*) [N·m]
  Vec3 stiffness = Vec3::Zero();       // k_i [N·m/rad]
  Vec3 rest_angle = Vec3::Zero();      // theta_0,i [rad]
  Vec3 preload = Vec3::Zero();         // spring torque at the set position, = G(q*) [N·m]
  Vec3 unconstrained = Vec3::Zero();   // least-squares k_i without the bound [N·m/rad]
  std::array<bool, 3> at_bound{false, false, false};
  Vec3 max_without = Vec3::Zero();  // max |G_i| over the samples [N·m]
  Vec3 rms_without = Vec3::Zero();  // RMS of G_i [N·m]
  Vec3 max_with = Vec3::Zero();     // max |G_i - tau_s,i| [N·m]
  Vec3 rms_with = Vec3::Zero();     // RMS of G_i - tau_s,i [N·m]
  double rms_all_without = 0.0;     // RMS over the three joints [N·m]
  double rms_all_with = 0.0;
  Vec3 mean_abs_without = Vec3::Zero();  // mean |G_i| [N·m]
  Vec3 mean_abs_with = Vec3::Zero();     // mean |G_i - tau_s,i| [N·m]
  std::vector<SpringSample> kept;
  // Least-squares cost sum_samples |r|² as a function of k (for checks and plots).
  double cost(const Vec3& k) const;
  // The springs, ready to store in a DeviceModel (enabled).
  Springs springs() const;

  // Sums behind cost(): per joint sum dG², sum dG dtheta, sum dtheta².
  Vec3 sum_dg2 = Vec3::Zero(), sum_dgdt = Vec3::Zero(), sum_dt2 = Vec3::Zero();
};

SpringResult runSprings(const DeviceModel& m, const SpringSettings& s,
                        AnalysisControl* control = nullptr);

namespace detail {
// The workspace inner loop's kinematics, specialised for speed and checked against deltaState /
// handleForward by the tests: platform p, cond(J_d), handle point h. Returns NoIntersection when
// the delta does not close, Singular when J_x or J_theta cannot be inverted.
struct FastKinematics {
  explicit FastKinematics(const DeviceModel& m);
  KinStatus delta(const Vec3& theta, Vec3& p, double& cond) const;
  Vec3 handleOffset(const Vec3& wrist) const;  // h - p for q4..q6 [m]
  Vec3 u[3];
  double R = 0.0, r = 0.0, l = 0.0, L = 0.0;
  Vec3 t5, t6, th;
};

// Membership of the reachable sets the joint sampling explores. platform(p): some joint angles
// 1-3 within the limits (either inverse-kinematics branch of every arm) close the delta at p, the
// forward solution gives p back and cond(J_d) <= cond_max. handle(h): some pose of the wrist grid
// (joints 4-6 within their limits, steps <= wrist_step, only along the joints the handle point
// depends on) puts the platform at a reachable point h - offset.
class ReachClassifier {
 public:
  static constexpr std::size_t kMaxWristPoses = 4096;
  ReachClassifier(const DeviceModel& m, double cond_max, double wrist_step);
  bool platform(const Vec3& p) const;
  bool handle(const Vec3& h) const;
  const std::vector<Vec3>& wristOffsets() const { return offsets_; }  // h - p per pose [m]
  double wristStep() const { return step_; }                          // as used [rad]

 private:
  FastKinematics fk_;
  Vec3 lo_, hi_;  // joints 1-3 limits [rad]
  double cond_max_;
  Box3 platform_box_;
  std::vector<Vec3> offsets_;
  double step_ = 0.0;
};

// Hit-or-miss over `box` with the settings' reach_points, seed, threads and required workspace
// (apex at apex_z): `classify` says whether a point is in the set (called from the workers at
// once: it must be thread-safe). Random stream `stream` of the seed; progress from
// progress_offset of progress_total. Returns points = 0 when cancelled before the end.
ReachEstimate hitOrMiss(const Box3& box, const WorkspaceSettings& s, double apex_z,
                        std::uint64_t stream, const std::function<bool(const Vec3&)>& classify,
                        AnalysisControl* control = nullptr, std::uint64_t progress_offset = 0,
                        std::uint64_t progress_total = 0);
}  // namespace detail

}  // namespace hapticon::core
