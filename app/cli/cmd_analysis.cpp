// SPDX-License-Identifier: MIT
// hapticon-cli workspace | accuracy | springs: the design-verification analyses of
// hapticon::core (core/include/hapticon/core/analysis/analysis.hpp) on the command line. Each
// prints one JSON document on stdout that echoes the seed, the sample count and every setting;
// lengths are reported in the unit their key names (…_mm, …_cm3, …_arcsec, …_nm = N·m, …_rad).
// `--out FILE` writes the kept samples as CSV (SI units). Bad input is a CliError (exit 2).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/analysis/analysis.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;

constexpr double kMm = 1e3;
constexpr double kCm3 = 1e6;
constexpr double kArcsec = 180.0 / core::kPi * 3600.0;
constexpr double kDeg = 180.0 / core::kPi;

json mm(const core::Vec3& v) {
  return toJson(core::Vec3(v * kMm));
}

// Runs a core analysis, turning its std::invalid_argument into a CliError (exit 2).
template <typename F>
auto guarded(F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw CliError(e.what());
  }
}

json throughput(std::uint64_t samples, double seconds) {
  return seconds > 0.0 ? json(double(samples) / seconds) : json(nullptr);
}

json histogramJson(const core::Histogram& h, double scale) {
  json counts = json::array();
  for (std::uint64_t c : h.counts)
    counts.push_back(c);
  return {{"lo", h.lo * scale},
          {"hi", h.hi * scale},
          {"counts", counts},
          {"overflow", h.overflow},
          {"underflow", h.underflow}};
}

// ---------------------------------------------------------------------------------------------

struct WorkspaceOptions {
  core::WorkspaceSettings s;
  std::string mode = "joint";
  std::string region = "sector";
  double voxel_mm = 5.0;
  double orientation_cell_mm = 20.0;
  double radius_mm = 280.0;
  double height_mm = 130.0;
  double apex_z_mm = std::nan("");
  double wrist_step_deg = 2.0;
  std::string out;
  bool detail = false;
};

json checkJson(const core::ConvergenceCheck& c, double scale) {
  return {{"half_points", c.half.value * scale},
          {"half_std_error", c.half.std_error * scale},
          {"all_points", c.full.value * scale},
          {"all_std_error", c.full.std_error * scale},
          {"z", c.z},
          {"consistent", c.consistent}};
}

json cloudJson(const core::CloudStats& c) {
  const core::ReachEstimate& r = c.reach;
  return {{"bbox_mm", json::array({mm(c.bbox.min), mm(c.bbox.max)})},
          {"volume_cm3", r.volume.value * kCm3},
          {"volume_std_error_cm3", r.volume.std_error * kCm3},
          {"volume_check_cm3", checkJson(r.volume_check, kCm3)},
          {"points", r.points},
          {"hits", r.hits},
          {"box_cm3", r.box_volume * kCm3},
          {"seconds", r.seconds},
          {"voxels_touched_by_samples", c.voxels}};
}

json coverageJson(const core::CloudStats& c) {
  const core::ReachEstimate& r = c.reach;
  return {{"fraction", r.coverage.value},
          {"std_error", r.coverage.std_error},
          {"check", checkJson(r.coverage_check, 1.0)},
          {"apex_z_mm", c.coverage.apex_z * kMm},
          {"reachable_outside_cm3", r.outside.value * kCm3},
          {"reachable_outside_std_error_cm3", r.outside.std_error * kCm3}};
}

void runWorkspaceCommand(CliContext& ctx, WorkspaceOptions o) {
  core::WorkspaceSettings& s = o.s;
  s.mode = o.mode == "grid" ? core::WorkspaceMode::Grid : core::WorkspaceMode::Joint;
  s.voxel = o.voxel_mm / kMm;
  s.wrist_step = o.wrist_step_deg / kDeg;
  s.orientation_cell = o.orientation_cell_mm / kMm;
  s.required.shape = o.region == "cap" ? core::RegionShape::Cap : core::RegionShape::Sector;
  s.required.radius = o.radius_mm / kMm;
  s.required.height = o.height_mm / kMm;
  s.required.fit_apex = std::isnan(o.apex_z_mm);
  if (!s.required.fit_apex) s.required.apex_z = o.apex_z_mm / kMm;
  const core::DeviceModel& m = ctx.model();
  const core::WorkspaceResult r = guarded([&] { return core::runWorkspace(m, s); });
  const core::WorkspaceSettings& rs = r.settings;

  const double alpha =
      rs.required.shape == core::RegionShape::Sector
          ? std::acos((rs.required.radius - rs.required.height) / rs.required.radius) * kDeg
          : 0.0;
  json region = {
      {"shape", o.region},
      {"radius_mm", rs.required.radius * kMm},
      {"height_mm", rs.required.height * kMm},
      {"axis", "+z (base frame), cap toward +z"},
      {"placement", rs.required.fit_apex ? "fit: apex on the z axis at the best coverage of the "
                                           "reachable voxel centres"
                                         : "fixed: apex_z_mm"},
      {"volume_cm3", rs.required.volume() * kCm3}};
  if (rs.required.shape == core::RegionShape::Sector) region["half_angle_deg"] = alpha;
  if (!rs.required.fit_apex) region["apex_z_mm"] = rs.required.apex_z * kMm;

  // Reachable rotation about joint 4 per handle cell (q5 and q6 are summarised alike).
  std::vector<double> q4_range;
  std::vector<double> min_range;
  for (const core::OrientationCell& c : r.orientation) {
    q4_range.push_back((c.max_angle[0] - c.min_angle[0]) * kDeg);
    min_range.push_back(c.minRange() * kDeg);
  }
  auto summary = [](std::vector<double> v) {
    if (v.empty()) return json(nullptr);
    std::sort(v.begin(), v.end());
    return json{{"min", v.front()}, {"median", v[v.size() / 2]}, {"max", v.back()}};
  };

  json doc = {
      {"command", "workspace"},
      {"seed", rs.seed},
      {"samples", r.samples},
      {"valid", r.valid},
      {"rejected",
       {{"closure", r.rejected_closure},
        {"limits", r.rejected_limits},
        {"singular", r.rejected_singular}}},
      {"cancelled", r.cancelled},
      {"platform", cloudJson(r.platform)},
      {"handle", cloudJson(r.handle)},
      {"coverage",
       {{"region", region},
        {"platform", coverageJson(r.platform)},
        {"handle", coverageJson(r.handle)}}},
      {"orientation",
       {{"cell_mm", rs.orientation_cell * kMm},
        {"cells", r.orientation.size()},
        {"q4_range_deg", summary(q4_range)},
        {"min_axis_range_deg", summary(min_range)}}},
      {"estimator",
       "hit-or-miss: points uniform in a box bounding the reachable set, each classified by "
       "inverse kinematics (handle: over the wrist grid); std errors are one sigma; the check "
       "compares the first half of the points with all of them (consistent: z <= 3)"},
      {"settings",
       {{"mode", o.mode},
        {"samples_requested", o.s.samples},
        {"reach_points", rs.reach_points},
        {"wrist_step_deg", r.wrist_step * kDeg},
        {"wrist_poses", r.wrist_poses},
        {"threads", rs.threads},
        {"cond_max", rs.cond_max},
        {"voxel_mm", rs.voxel * kMm},
        {"orientation_cell_mm", rs.orientation_cell * kMm},
        {"keep", rs.keep},
        {"device", m.name}}},
      {"seconds", r.seconds},
      {"loop_seconds", r.loop_seconds},
      {"throughput_per_s", throughput(r.samples, r.loop_seconds)},
      {"loop_cpu_seconds", r.loop_cpu_seconds},
      {"throughput_per_cpu_s", throughput(r.samples, r.loop_cpu_seconds)},
      {"kept", r.kept.size()},
  };
  if (o.detail) {
    doc["cond_histogram"] = histogramJson(r.cond_histogram, 1.0);
    json cells = json::array();
    for (const core::OrientationCell& c : r.orientation) {
      cells.push_back({{"centre_mm", mm(c.centre)},
                       {"count", c.count},
                       {"min_deg", toJson(core::Vec3(c.min_angle * kDeg))},
                       {"max_deg", toJson(core::Vec3(c.max_angle * kDeg))}});
    }
    doc["orientation"]["cells_detail"] = cells;
  }
  if (!o.out.empty()) {
    writeCsvOrFail(o.out, [&r](std::ostream& f) {
      f << "q1,q2,q3,q4,q5,q6,px,py,pz,hx,hy,hz,cond\n";
      for (const core::WorkspaceSample& w : r.kept) {
        for (int i = 0; i < 6; ++i)
          f << w.q[i] << ',';
        for (int i = 0; i < 3; ++i)
          f << w.platform[i] << ',';
        for (int i = 0; i < 3; ++i)
          f << w.handle[i] << ',';
        f << w.cond << '\n';
      }
    });
    doc["out"] = o.out;
  }
  ctx.print(doc);
}

void addWorkspace(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<WorkspaceOptions>();
  CLI::App* sub = app.add_subcommand(
      "workspace",
      "Workspace Monte Carlo: reachable platform and handle positions, volume and coverage of "
      "the required workspace (hit-or-miss, with standard errors), reachable wrist rotation per "
      "position");
  sub->add_option("--samples", o->s.samples, "Joint-space draws (joint mode)")
      ->check(unsignedIn(1, std::uint64_t(1) << 40));
  sub->add_option("--seed", o->s.seed, "Random seed")->check(seedValue());
  sub->add_option("--threads", o->s.threads, "Worker threads (0 = all cores)")
      ->check(unsignedIn(0, 1024));
  sub->add_option("--mode", o->mode,
                  "joint: q uniform over the joint-limit box; grid: platform points at the voxel "
                  "centres, inverse kinematics, kept within the joint limits")
      ->check(CLI::IsMember({"joint", "grid"}));
  sub->add_option("--cond-max", o->s.cond_max,
                  "Keep configurations whose J_d condition number is at most this")
      ->check(finiteIn(1.0, 1e12));
  sub->add_option("--voxel-mm", o->voxel_mm,
                  "Voxel edge of the views and of the required workspace's placement [mm]")
      ->check(positiveUpTo(1000.0));
  sub->add_option("--reach-points", o->s.reach_points,
                  "Hit-or-miss points per reachable set (platform, handle) for the volume and "
                  "coverage")
      ->check(unsignedIn(2, std::uint64_t(1) << 36));
  sub->add_option("--wrist-step-deg", o->wrist_step_deg,
                  "Largest wrist-grid step of the handle classifier [deg]")
      ->check(finiteIn(0.01, 90.0));
  sub->add_option("--orientation-cell-mm", o->orientation_cell_mm,
                  "Cell edge of the orientation-range map [mm]")
      ->check(positiveUpTo(1000.0));
  sub->add_option("--keep", o->s.keep, "Valid samples kept for --out (evenly strided)")
      ->check(unsignedIn(0, 1u << 30));
  sub->add_option("--region", o->region,
                  "Required workspace: sector (cone + cap) or cap (spherical segment)")
      ->check(CLI::IsMember({"sector", "cap"}));
  sub->add_option("--region-radius-mm", o->radius_mm, "Required workspace: ball radius [mm]")
      ->check(positiveUpTo(10000.0));
  sub->add_option("--region-height-mm", o->height_mm, "Required workspace: cap height [mm]")
      ->check(positiveUpTo(20000.0));
  sub->add_option("--apex-z-mm", o->apex_z_mm,
                  "Required workspace apex (ball centre) on the z axis [mm]; default: placed "
                  "where the coverage is greatest")
      ->check(finiteIn(-10000.0, 10000.0));
  sub->add_option("--out", o->out, "Write the kept samples as CSV (q [rad], p, h [m], cond)");
  sub->add_flag("--detail", o->detail,
                "Add the condition-number histogram and the orientation map");
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { runWorkspaceCommand(ctx, *o); }; });
}

// ---------------------------------------------------------------------------------------------

struct AccuracyOptions {
  core::AccuracySettings s;
  std::string mode = "uniform";
  double encoder_arcsec = std::nan("");
  double map_cell_mm = 10.0;
  std::string out;
  bool detail = false;
};

json errorJson(const core::ErrorStats& e) {
  return {{"max_abs_mm", mm(e.max_abs)},
          {"mean_abs_mm", mm(e.mean_abs)},
          {"std_abs_mm", mm(e.std_abs)},
          {"norm_mm",
           {{"max", e.norm_max * kMm}, {"mean", e.norm_mean * kMm}, {"std", e.norm_std * kMm}}}};
}

json mapJson(const core::ErrorMap& m) {
  static const char* const kAxis[3] = {"x", "y", "z"};
  json mean = json::array(), mx = json::array(), count = json::array();
  for (std::size_t i = 0; i < m.count.size(); ++i) {
    mean.push_back(m.mean_norm[i] * kMm);
    mx.push_back(m.max_norm[i] * kMm);
    count.push_back(m.count[i]);
  }
  return {{"plane", std::string(kAxis[m.axis_u]) + kAxis[m.axis_v]},
          {"u0_mm", m.u0 * kMm},
          {"v0_mm", m.v0 * kMm},
          {"cell_mm", m.cell * kMm},
          {"nu", m.nu},
          {"nv", m.nv},
          {"mean_norm_mm", mean},
          {"max_norm_mm", mx},
          {"count", count}};
}

void runAccuracyCommand(CliContext& ctx, AccuracyOptions o) {
  const core::DeviceModel& m = ctx.model();
  core::AccuracySettings& s = o.s;
  const double arcsec =
      std::isnan(o.encoder_arcsec) ? m.encoders.accuracy_arcsec : o.encoder_arcsec;
  if (!(arcsec > 0.0) || !std::isfinite(arcsec)) {
    throw CliError("--encoder-arcsec: expected a positive number of arcseconds, got " +
                   std::to_string(arcsec));
  }
  s.encoder_error = arcsec / kArcsec;
  s.mode = o.mode == "corners" ? core::ErrorMode::Corners : core::ErrorMode::Uniform;
  s.map_cell = o.map_cell_mm / kMm;
  const core::AccuracyResult r = guarded([&] { return core::runAccuracy(m, s); });
  const core::AccuracySettings& rs = r.settings;
  json doc = {
      {"command", "accuracy"},
      {"seed", rs.seed},
      {"samples", r.samples},
      {"valid", r.valid},
      {"rejected", r.rejected},
      {"failed_perturbations", r.failed_perturbations},
      {"cancelled", r.cancelled},
      {"platform", errorJson(r.platform)},
      {"handle", errorJson(r.handle)},
      {"orientation_arcsec",
       {{"max", r.orientation.max * kArcsec},
        {"mean", r.orientation.mean * kArcsec},
        {"std", r.orientation.std * kArcsec}}},
      {"settings",
       {{"mode", o.mode},
        {"encoder_arcsec", arcsec},
        {"perturbations", rs.perturbations},
        {"threads", rs.threads},
        {"cond_max", rs.cond_max},
        {"map_cell_mm", rs.map_cell * kMm},
        {"histogram_bins", rs.histogram_bins},
        {"keep", rs.keep},
        {"device", m.name}}},
      {"paper_table1",
       {{"max_abs_mm", {2.2, 2.2, 1.6}},
        {"mean_abs_mm", {1.4, 1.3, 0.9}},
        {"std_abs_mm", {0.3, 0.2, 0.3}},
        {"orientation_arcsec", 450.0},
        {"note",
         "paper's Table 1 (norm rows garbled in the source; see docs/analysis-results.md)"}}},
      {"seconds", r.seconds},
      {"loop_seconds", r.loop_seconds},
      {"throughput_per_s", throughput(r.samples, r.loop_seconds)},
      {"loop_cpu_seconds", r.loop_cpu_seconds},
      {"throughput_per_cpu_s", throughput(r.samples, r.loop_cpu_seconds)},
      {"kept", r.kept.size()},
  };
  if (o.detail) {
    json maps = json::object();
    json hists = json::object();
    static const char* const kPlanes[3] = {"xy", "xz", "yz"};
    static const char* const kAxes[3] = {"x", "y", "z"};
    for (std::size_t k = 0; k < 3; ++k) {
      maps["platform"][kPlanes[k]] = mapJson(r.platform_maps[k]);
      maps["handle"][kPlanes[k]] = mapJson(r.handle_maps[k]);
      hists["platform_abs_mm"][kAxes[k]] = histogramJson(r.platform_abs_hist[k], kMm);
      hists["handle_abs_mm"][kAxes[k]] = histogramJson(r.handle_abs_hist[k], kMm);
    }
    hists["platform_norm_mm"] = histogramJson(r.platform_norm_hist, kMm);
    hists["handle_norm_mm"] = histogramJson(r.handle_norm_hist, kMm);
    hists["orientation_arcsec"] = histogramJson(r.orientation_hist, kArcsec);
    doc["maps"] = maps;
    doc["histograms"] = hists;
  }
  if (!o.out.empty()) {
    writeCsvOrFail(o.out, [&r](std::ostream& f) {
      f << "q1,q2,q3,q4,q5,q6,px,py,pz,hx,hy,hz,epx,epy,epz,ehx,ehy,ehz,eo\n";
      for (const core::AccuracySample& a : r.kept) {
        for (int i = 0; i < 6; ++i)
          f << a.q[i] << ',';
        for (const core::Vec3* v : {&a.platform, &a.handle, &a.platform_error, &a.handle_error}) {
          for (int i = 0; i < 3; ++i)
            f << (*v)[i] << ',';
        }
        f << a.orientation_error << '\n';
      }
    });
    doc["out"] = o.out;
  }
  ctx.print(doc);
}

void addAccuracy(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<AccuracyOptions>();
  CLI::App* sub = app.add_subcommand(
      "accuracy",
      "Accuracy Monte Carlo: encoder errors propagated through the full forward kinematics "
      "(the paper's Table 1, error maps and distributions)");
  sub->add_option("--samples", o->s.samples, "Poses")->check(unsignedIn(1, std::uint64_t(1) << 40));
  sub->add_option("--encoder-arcsec", o->encoder_arcsec,
                  "Encoder error bound per joint [arcsec] (default: the device's accuracy)")
      ->check(positiveUpTo(36000.0));
  sub->add_option("--seed", o->s.seed, "Random seed")->check(seedValue());
  sub->add_option("--threads", o->s.threads, "Worker threads (0 = all cores)")
      ->check(unsignedIn(0, 1024));
  sub->add_option("--mode", o->mode,
                  "uniform: errors uniform in [-e, e] per joint; corners: the worst of the 64 "
                  "combinations of +-e")
      ->check(CLI::IsMember({"uniform", "corners"}));
  sub->add_option("--perturbations", o->s.perturbations, "Uniform mode: error draws per pose")
      ->check(unsignedIn(1, std::uint64_t(1) << 20));
  sub->add_option("--cond-max", o->s.cond_max,
                  "Keep poses whose J_d condition number is at most this")
      ->check(finiteIn(1.0, 1e12));
  sub->add_option("--map-cell-mm", o->map_cell_mm, "Error-map bin edge [mm]")
      ->check(positiveUpTo(1000.0));
  sub->add_option("--bins", o->s.histogram_bins, "Histogram bins")->check(unsignedIn(1, 100000));
  sub->add_option("--keep", o->s.keep, "Poses kept for --out (evenly strided)")
      ->check(unsignedIn(0, 1u << 30));
  sub->add_option("--out", o->out, "Write the kept poses and their errors as CSV (SI units)");
  sub->add_flag("--detail", o->detail, "Add the error maps (figure 4) and histograms (figure 5)");
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { runAccuracyCommand(ctx, *o); }; });
}

// ---------------------------------------------------------------------------------------------

struct SpringOptions {
  core::SpringSettings s;
  std::string set_position = "0,0,0";
  std::string set_wrist = "0,0,0";
  std::string out;
  std::string write_device;
};

json residualJson(const core::Vec3& max, const core::Vec3& rms, const core::Vec3& mean_abs,
                  double rms_all) {
  return {{"max_nm", toJson(max)},
          {"rms_nm", toJson(rms)},
          {"mean_abs_nm", toJson(mean_abs)},
          {"rms_all_nm", rms_all}};
}

void runSpringsCommand(CliContext& ctx, SpringOptions o) {
  core::SpringSettings& s = o.s;
  const std::vector<double> q = parseNumberList(o.set_position, 3, "--set-position");
  const std::vector<double> w = parseNumberList(o.set_wrist, 3, "--set-wrist");
  s.set_position = core::Vec3(q[0], q[1], q[2]);
  s.set_wrist = core::Vec3(w[0], w[1], w[2]);
  const core::DeviceModel& m = ctx.model();
  const core::SpringResult r = guarded([&] { return core::runSprings(m, s); });
  const core::SpringSettings& rs = r.settings;
  json at_bound = json::array();
  for (bool b : r.at_bound)
    at_bound.push_back(b);
  core::Vec3 saved_rms, saved_max;
  for (int i = 0; i < 3; ++i) {
    saved_rms[i] = r.rms_without[i] > 0.0 ? 100.0 * (1.0 - r.rms_with[i] / r.rms_without[i]) : 0.0;
    saved_max[i] = r.max_without[i] > 0.0 ? 100.0 * (1.0 - r.max_with[i] / r.max_without[i]) : 0.0;
  }
  json doc = {
      {"command", "springs"},
      {"seed", rs.seed},
      {"samples", r.samples},
      {"valid", r.valid},
      {"cancelled", r.cancelled},
      {"set_position_rad", toJson(rs.set_position)},
      {"set_wrist_rad", toJson(rs.set_wrist)},
      {"gravity_at_set_nm", toJson(r.gravity_at_set)},
      {"stiffness_nm_per_rad", toJson(r.stiffness)},
      {"unconstrained_stiffness_nm_per_rad", toJson(r.unconstrained)},
      {"at_windup_bound", at_bound},
      {"rest_angle_rad", toJson(r.rest_angle)},
      {"preload_nm", toJson(r.preload)},
      {"residual",
       {{"without_springs",
         residualJson(r.max_without, r.rms_without, r.mean_abs_without, r.rms_all_without)},
        {"with_springs", residualJson(r.max_with, r.rms_with, r.mean_abs_with, r.rms_all_with)}}},
      {"torque_saved",
       {{"rms_percent", toJson(saved_rms)},
        {"max_percent", toJson(saved_max)},
        {"mean_abs_nm", toJson(core::Vec3(r.mean_abs_without - r.mean_abs_with))},
        {"rms_all_percent",
         r.rms_all_without > 0.0 ? 100.0 * (1.0 - r.rms_all_with / r.rms_all_without) : 0.0}}},
      {"settings",
       {{"threads", rs.threads},
        {"cond_max", rs.cond_max},
        {"max_windup_rad", rs.max_windup},
        {"keep", rs.keep},
        {"device", m.name}}},
      {"seconds", r.seconds},
  };
  if (!o.out.empty()) {
    writeCsvOrFail(o.out, [&r](std::ostream& f) {
      f << "q1,q2,q3,q4,q5,q6,px,py,pz,g1,g2,g3,r1,r2,r3\n";
      for (const core::SpringSample& k : r.kept) {
        for (int i = 0; i < 6; ++i)
          f << k.q[i] << ',';
        for (const core::Vec3* v : {&k.platform, &k.gravity}) {
          for (int i = 0; i < 3; ++i)
            f << (*v)[i] << ',';
        }
        f << k.residual[0] << ',' << k.residual[1] << ',' << k.residual[2] << '\n';
      }
    });
    doc["out"] = o.out;
  }
  if (!o.write_device.empty()) {
    core::DeviceModel sprung = m;
    sprung.springs = r.springs();
    std::ofstream f(o.write_device);
    if (!f) throw CliError("--write-device: cannot open '" + o.write_device + "' for writing");
    f << core::deviceModelToJson(sprung) << '\n';
    if (!f) throw CliError("--write-device: writing '" + o.write_device + "' failed");
    doc["device_written"] = o.write_device;
  }
  ctx.print(doc);
}

void addSprings(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<SpringOptions>();
  CLI::App* sub = app.add_subcommand(
      "springs",
      "Fit the gravity-compensation torsion springs of joints 1-3 to a set position "
      "(least squares over the workspace, exact balance at the set position)");
  sub->add_option("--set-position", o->set_position,
                  "Set position theta*_1..3 [rad], comma-separated (default: home 0,0,0)");
  sub->add_option("--set-wrist", o->set_wrist, "Wrist q4..q6 at the set position [rad]");
  sub->add_option("--samples", o->s.samples, "Workspace samples")
      ->check(unsignedIn(1, std::uint64_t(1) << 36));
  sub->add_option("--seed", o->s.seed, "Random seed")->check(seedValue());
  sub->add_option("--threads", o->s.threads, "Worker threads (0 = all cores)")
      ->check(unsignedIn(0, 1024));
  sub->add_option("--cond-max", o->s.cond_max,
                  "Keep samples whose J_d condition number is at most this")
      ->check(finiteIn(1.0, 1e12));
  sub->add_option("--max-windup", o->s.max_windup,
                  "Largest spring wind-up |theta* - theta_0| [rad] (bounds the softest spring; the "
                  "rest angle also stays within +-pi)")
      ->check(positiveUpTo(100.0));
  sub->add_option("--keep", o->s.keep, "Samples kept for --out")->check(unsignedIn(0, 1u << 30));
  sub->add_option("--out", o->out, "Write the kept samples (q, p, G, residual) as CSV");
  sub->add_option("--write-device", o->write_device,
                  "Write the device description with the fitted springs (enabled) to this file");
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { runSpringsCommand(ctx, *o); }; });
}

}  // namespace

void registerAnalysisCommands(CLI::App& app, CliContext& ctx) {
  addWorkspace(app, ctx);
  addAccuracy(app, ctx);
  addSprings(app, ctx);
}

}  // namespace hapticon::cli
