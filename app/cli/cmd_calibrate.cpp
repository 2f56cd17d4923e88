// SPDX-License-Identifier: MIT
// hapticon-cli calibrate / calibration-check (docs/calibration.md): the calibration run headless
// by the engine on a device backend, its identification, the calibrated description written
// (only when every quality check passes), and a JSON report.

#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "backend_options.hpp"
#include "cli_app.hpp"
#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/calibration/calibration_run.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;

struct CalibrateOptions {
  BackendOptions dev;
  std::string steps = "homing,gravity,friction,check";
  std::uint64_t seed = 1;
  double rate_hz = 1000.0;
  int gravity_poses = 20;
  std::string out;
  bool realtime = false;           // sim: run the engine in real time instead of stepped
  bool confirm_hands_off = false;  // required for a real device
};

constexpr double kRadToDeg = 180.0 / core::kPi;

json degrees(const core::Vec7& v) {
  json a = json::array();
  for (int i = 0; i < 7; ++i)
    a.push_back(v(i) * kRadToDeg);
  return a;
}

// Runs one program on a fresh engine for `model` (each run connects anew: a sim plant starts
// from rest, a CANopen link is configured again).
std::unique_ptr<core::CalibrationProgram> runOnEngine(const core::DeviceModel& model,
                                                      const CalibrateOptions& o,
                                                      const core::CalibrationSettings& settings,
                                                      const std::string& command) {
  if (o.dev.backend != "sim" && !o.confirm_hands_off) {
    throw CliError(command +
                   ": the device will move by itself; take your hands off it, keep "
                   "the e-stop at hand and pass --confirm-hands-off");
  }
  if (!(o.rate_hz >= core::kMinEngineRate && o.rate_hz <= core::kMaxEngineRate)) {
    throw CliError("--rate: " + std::to_string(o.rate_hz) + " Hz is out of range (expected " +
                   std::to_string(int(core::kMinEngineRate)) + " to " +
                   std::to_string(int(core::kMaxEngineRate)) + " Hz)");
  }
  std::unique_ptr<core::CalibrationProgram> program;
  try {
    program = std::make_unique<core::CalibrationProgram>(model, settings, o.rate_hz);
  } catch (const std::invalid_argument& e) {
    throw CliError(command + ": " + e.what());
  }
  Backend backend = makeBackendOrFail(model, o.rate_hz, o.seed, o.dev, false, command);
  if (const char* why = backend.device->calibrationRefusal()) {
    throw CliError(command + ": " + why + " (--scenario " + o.dev.scenario + ")");
  }
  const bool stepped = backend.device->simulated() && !o.realtime;
  // Fixed tuning: the calibration's speed checks read the estimate while the program moves the
  // device, and the description is the one being identified (not one to self-tune on).
  auto estimator = core::makeFixedEstimator(core::estimatorNames().front(), model, o.rate_hz);
  core::EngineOptions eo;
  eo.rate_hz = o.rate_hz;
  eo.try_realtime = !stepped;
  eo.lock_memory = !stepped;
  core::Engine engine(model, std::move(backend.device), std::move(estimator), eo);
  engine.connect();
  auto done = core::runCalibrationProgram(engine, std::move(program), stepped);
  engine.disconnect();
  return done;
}

json gravityJson(const core::DeviceModel& nominal, const core::GravityResult& g) {
  const core::GravityVec pi_nom = core::gravityParameters(nominal);
  json params = json::array();
  for (int k = 0; k < core::kGravityParams; ++k) {
    if (!g.estimated[static_cast<std::size_t>(k)]) continue;
    params.push_back({{"name", std::string(core::gravityParamName(k))},
                      {"unit", std::string(core::gravityParamUnit(k))},
                      {"nominal", pi_nom(k)},
                      {"identified", g.pi(k)},
                      {"std", g.pi_std(k)},
                      {"identifiable", g.identifiable[static_cast<std::size_t>(k)]}});
  }
  json base = json::array();
  for (const core::BaseParameter& b : g.base)
    base.push_back({{"name", b.name}, {"value", b.value}, {"std", b.std}});
  json res = json::array(), hold = json::array();
  for (int j = 0; j < 6; ++j) {
    res.push_back(g.residual_rms(j));
    hold.push_back(g.holdout_rms(j));
  }
  json poses = json::array();
  for (const auto& r : g.residuals)
    poses.push_back({{"pose", r.pose},
                     {"approach", r.approach},
                     {"held_out", r.held_out},
                     {"residual_nm", toJson(r.residual)}});
  return {{"parameters", params},
          {"base_parameters", base},
          {"rank", g.rank},
          {"condition_number", g.condition_number},
          {"gravity", toJson(g.g)},
          {"tilt_deg", g.tilt_deg},
          {"tilt_std_deg", g.tilt_std_deg},
          {"residual_rms_nm", res},
          {"holdout_rms_nm", hold},
          {"poses", {{"fit", g.poses_fit}, {"held_out", g.poses_held_out}}},
          {"pose_residuals", poses}};
}

json checkJson(const core::CheckResult& c) {
  json j = {{"passed", c.passed},
            {"poses", c.poses},
            {"residual_force_n", {{"rms", c.force_rms}, {"max", c.force_max}}},
            {"residual_moment_nm", {{"rms", c.moment_rms}}},
            {"residual_torque_nm",
             {{"rms", toJson(c.torque_rms)},
              {"max", toJson(c.torque_max)},
              {"tolerance", toJson(c.torque_tolerance)}}},
            {"failures", c.failures}};
  if (c.stops_checked) {
    j["stop_error_deg"] = degrees(c.stop_error);
    j["stop_tolerance_deg"] = c.stop_tolerance * kRadToDeg;
  }
  return j;
}

void calibrate(CliContext& ctx, const CalibrateOptions& o) {
  if (o.out.empty()) throw CliError("calibrate: --out CALIBRATED.json is required");
  core::CalibrationSettings settings;
  try {
    settings.steps = core::parseCalibrationSteps(o.steps);
  } catch (const std::invalid_argument& e) {
    throw CliError(std::string("--steps: ") + e.what());
  }
  settings.seed = o.seed;
  settings.gravity_poses = o.gravity_poses;
  // Checked with every chosen step: `--steps check` alone is a valid choice.
  if (const char* why = core::validate(settings)) throw CliError(std::string("calibrate: ") + why);
  const bool with_check = settings.steps.check;
  settings.steps.check = false;  // the check runs on the calibrated description, below
  const core::DeviceModel& nominal = ctx.model();

  json doc;
  doc["steps"] = o.steps;
  core::CalibrationResult r;
  double duration = 0.0;
  if (settings.steps.homing || settings.steps.gravity || settings.steps.friction) {
    auto program = runOnEngine(nominal, o, settings, "calibrate");
    r = core::identifyCalibration(nominal, *program);
    duration += program->duration();
  } else {
    r.calibrated = nominal;
  }
  if (with_check && r.ok()) {
    core::CalibrationSettings cs = settings;
    cs.steps = core::CalibrationSteps{false, false, false, true};
    auto check = runOnEngine(r.calibrated, o, cs, "calibrate");
    duration += check->duration();
    if (check->state() != core::ProgramState::Done) {
      r.failures.push_back(std::string("check: ") + check->abortReason());
    } else {
      r.check = core::evaluateCheck(r.calibrated, *check);
      for (const std::string& f : r.check.failures)
        r.failures.push_back(f);
    }
  }
  doc["duration_s"] = duration;
  if (settings.steps.homing && r.offsets.done) {
    doc["encoder_offset_deg"] = degrees(r.calibrated.encoders.zero_offset);
    doc["encoder_offset_std_deg"] = degrees(r.offsets.offset_std);
    doc["homing"] = {{"stop_stiffness_nm_per_rad",
                      {{"lower", toJson(r.offsets.stiffness_lower)},
                       {"upper", toJson(r.offsets.stiffness_upper)}}},
                     {"range_error_deg", degrees(r.offsets.range_error)}};
  }
  if (settings.steps.gravity && r.gravity.done) doc["gravity"] = gravityJson(nominal, r.gravity);
  if (settings.steps.friction && r.friction.done) {
    doc["friction"] = {{"viscous", toJson(r.friction.viscous)},
                       {"coulomb", toJson(r.friction.coulomb)},
                       {"residual_nm", toJson(r.friction.residual)}};
  }
  if (r.check.done) doc["check"] = checkJson(r.check);
  doc["failures"] = r.failures;
  doc["written"] = false;
  if (r.ok()) {
    const std::string text = core::deviceModelToJson(r.calibrated);
    core::parseDeviceModel(text, o.out);  // what any reader will get: it must load
    std::ofstream f(o.out, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw CliError("--out: cannot write '" + o.out + "'");
    doc["written"] = true;
    doc["out"] = o.out;
  }
  ctx.print(doc);
  if (!r.ok()) {
    std::string why = "calibrate: nothing written, the result failed its quality checks:";
    for (const std::string& f : r.failures)
      why += "\n  " + f;
    throw CliResultFailure(why);
  }
}

void calibrationCheck(CliContext& ctx, const CalibrateOptions& o) {
  core::CalibrationSettings settings;
  settings.steps = core::CalibrationSteps{false, false, false, true};
  settings.seed = o.seed;
  const core::DeviceModel& model = ctx.model();
  auto program = runOnEngine(model, o, settings, "calibration-check");
  core::CheckResult c;
  if (program->state() == core::ProgramState::Done) {
    c = core::evaluateCheck(model, *program);
  } else {
    c.failures.push_back(std::string("check: ") + program->abortReason());
  }
  json doc = checkJson(c);
  doc["duration_s"] = program->duration();
  doc["calibrated"] = !model.calibration.json.empty();
  ctx.print(doc);
  if (!c.passed) throw CliResultFailure("calibration-check: failed (see \"failures\")");
}

struct AsBuiltOptions {
  std::uint64_t seed = 1;
  core::AsBuiltSpread spread;
  bool no_friction = false;
  std::string out;
};

void asBuilt(CliContext& ctx, const AsBuiltOptions& o) {
  core::AsBuiltSpread spread = o.spread;
  spread.friction = !o.no_friction;
  if (!(spread.offset_deg >= 0.0 && spread.offset_deg <= 30.0))
    throw CliError("--offset-deg: expected 0 to 30 [deg]");
  if (!(spread.mass >= 0.0 && spread.mass < 0.9)) throw CliError("--mass: expected 0 to 0.9");
  if (!(spread.com_mm >= 0.0 && spread.com_mm <= 50.0))
    throw CliError("--com-mm: expected 0 to 50");
  if (!(spread.tilt_deg >= 0.0 && spread.tilt_deg <= 30.0))
    throw CliError("--tilt-deg: expected 0 to 30 [deg]");
  const core::DeviceModel unit = core::makeAsBuiltUnit(ctx.model(), o.seed, spread);
  const std::string text = core::deviceModelToJson(unit);
  std::ofstream f(o.out, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw CliError("--out: cannot write '" + o.out + "'");
  ctx.print(
      {{"out", o.out},
       {"seed", o.seed},
       {"encoder_offset_deg", degrees(unit.encoders.zero_offset)},
       {"gravity", toJson(unit.gravity.g)},
       {"masses",
        {{"upper_arm", unit.inertia.upper_arm_mass},
         {"forearm", unit.inertia.forearm_mass},
         {"platform", unit.inertia.platform_mass},
         {"wrist",
          {unit.inertia.wrist[0].mass, unit.inertia.wrist[1].mass, unit.inertia.wrist[2].mass}}}}});
}

struct ErrorOptions {
  std::string truth;
  std::string nominal;
  int poses = 200;
  std::uint64_t seed = 1;
  double drift_s = 0.5;
};

struct StaticError {
  core::Vec6 rms = core::Vec6::Zero();
  core::Vec6 max = core::Vec6::Zero();
  double rms_norm = 0.0;  // sqrt(mean |e|^2) over poses [N*m]
};

StaticError staticError(const core::DeviceModel& m, const core::DeviceModel& truth,
                        const std::vector<core::Vec6>& poses) {
  StaticError e;
  auto load = [](const core::DeviceModel& d, const core::Vec6& q) {
    core::Vec6 G = core::Vec6::Zero();
    if (core::computeGravity(d, q, G) != core::KinStatus::Ok) G.setZero();
    return core::Vec6(G - core::springTorques(d, q));
  };
  for (const core::Vec6& q : poses) {
    const core::Vec6 d = load(m, q) - load(truth, q);
    e.rms += d.cwiseAbs2();
    e.max = e.max.cwiseMax(d.cwiseAbs());
    e.rms_norm += d.squaredNorm();
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, poses.size()));
  e.rms = (e.rms / n).cwiseSqrt();
  e.rms_norm = std::sqrt(e.rms_norm / n);
  return e;
}

// Hands off, force on, gravity compensation only: how fast the true handle drifts [mm/s].
double handleDrift(const core::DeviceModel& m, const std::string& truth_path, double seconds) {
  BackendOptions bo;
  bo.plant_device = truth_path;
  Backend b = makeBackendOrFail(m, 1000.0, 1, bo, false, "calibration-error");
  core::Engine engine(m, std::move(b.device),
                      core::makeFixedEstimator(core::estimatorNames().front(), m, 1000.0));
  engine.connect();
  auto sub = engine.subscribe();
  const auto t = engine.enableForce(true);
  engine.runCycles(1);
  if (!t.posted() || !engine.commandResult(t.seq) || !engine.commandResult(t.seq)->ok)
    throw std::runtime_error("calibration-error: force output could not be enabled");
  core::TelemetrySample s, first, last;
  bool have = false;
  const auto cycles = static_cast<std::uint64_t>(seconds * 1000.0);
  for (std::uint64_t k = 0; k < cycles; k += 100) {
    engine.runCycles(100);
    while (sub->pop(s)) {
      if (!have) first = s;
      have = true;
      last = s;
    }
  }
  if (!have) return 0.0;
  core::HandlePose p0, p1;
  core::handleForward(m, first.true_q.head<6>(), p0);
  core::handleForward(m, last.true_q.head<6>(), p1);
  const double dt = last.t - first.t;
  return dt > 0.0 ? (p1.position - p0.position).norm() / dt * 1e3 : 0.0;
}

void calibrationError(CliContext& ctx, const ErrorOptions& o) {
  if (o.truth.empty()) throw CliError("calibration-error: --truth UNIT.json is required");
  const core::DeviceModel& m = ctx.model();
  const core::DeviceModel truth = core::loadDeviceModel(o.truth);
  std::mt19937_64 rng(o.seed);
  std::vector<core::Vec6> poses;
  while (static_cast<int>(poses.size()) < o.poses) {
    core::Vec6 q;
    for (int i = 0; i < 6; ++i) {
      const double margin = core::degToRad(i < 3 ? 10.0 : 15.0);
      std::uniform_real_distribution<double> u(truth.limits.lower(i) + margin,
                                               truth.limits.upper(i) - margin);
      q(i) = u(rng);
    }
    core::Vec3 p;
    if (core::deltaForward(truth, q.head<3>(), p) == core::KinStatus::Ok) poses.push_back(q);
  }
  const StaticError e = staticError(m, truth, poses);
  const core::Vec7 off =
      (m.encoders.zero_offset - truth.encoders.zero_offset) * (180.0 / core::kPi * 3600.0);
  json doc;
  doc["encoder_offset_error_arcsec"] = toJson(off);
  doc["static_residual_nm"] = {
      {"rms", toJson(e.rms)}, {"max", toJson(e.max)}, {"rms_norm", e.rms_norm}};
  doc["tilt_error_deg"] = core::radToDeg(
      std::acos(std::clamp(m.gravity.g.normalized().dot(truth.gravity.g.normalized()), -1.0, 1.0)));
  doc["poses"] = o.poses;
  doc["handle_drift_mm_s"] = handleDrift(m, o.truth, o.drift_s);
  if (!o.nominal.empty()) {
    const core::DeviceModel nominal = core::loadDeviceModel(o.nominal);
    const StaticError en = staticError(nominal, truth, poses);
    doc["nominal_static_residual_nm"] = {{"rms", toJson(en.rms)}, {"rms_norm", en.rms_norm}};
    doc["static_residual_ratio"] = en.rms_norm > 0.0 ? e.rms_norm / en.rms_norm : 0.0;
    doc["nominal_handle_drift_mm_s"] = handleDrift(nominal, o.truth, o.drift_s);
  }
  ctx.print(doc);
}

void addCommon(CLI::App* sub, CalibrateOptions& o) {
  sub->add_option("--backend", o.dev.backend, "Device backend: sim, canopen");
  addBackendOptions(sub, o.dev);
  sub->add_option("--scenario", o.dev.scenario,
                  "sim: the simulated world (default static; one that moves the handle, such as "
                  "operator, is refused)");
  sub->add_option("--seed", o.seed, "Seed of the poses (and of the simulated unit's encoders)")
      ->check(seedValue());
  sub->add_option("--rate", o.rate_hz, "Control rate [Hz], 100 to 4000")
      ->check(finiteIn(core::kMinEngineRate, core::kMaxEngineRate));
  sub->add_flag("--realtime", o.realtime,
                "sim: run the engine in real time (default: stepped, as fast as possible)");
  sub->add_flag("--confirm-hands-off", o.confirm_hands_off,
                "Required for a real device: nobody holds it, the e-stop is at hand");
}

}  // namespace

void registerCalibrateCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Calibrate the device the global --device describes: the engine drives it by itself "
      "(homing into the stops, static poses, friction sweeps), identifies the encoder zeros, the "
      "gravity and spring model and the friction, checks the result on new poses, and writes the "
      "calibrated description to --out only if every quality check passes. Prints a JSON report "
      "{\"steps\", \"duration_s\", \"encoder_offset_deg\", \"encoder_offset_std_deg\", "
      "\"gravity\": {...}, \"friction\": {...}, \"check\": {...}, \"failures\", \"written\"}; "
      "exit status 1 when nothing was written.");
  addCommon(sub, *o);
  sub->add_option("--steps", o->steps, "Comma-separated: homing,gravity,friction,check");
  sub->add_option("--gravity-poses", o->gravity_poses, "Static poses of the gravity step, 20-60")
      ->check(integerIn(20, 60));
  sub->add_option("--out", o->out, "The calibrated description to write")->required();
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { calibrate(ctx, *o); }; });

  auto c = std::make_shared<CalibrateOptions>();
  CLI::App* chk = app.add_subcommand(
      "calibration-check",
      "The short verification of a calibrated description (global --device): touches the lower "
      "stops and holds a few new poses; reports the residual handle force and joint torques "
      "against the description's model and where the stops read. Exit status 1 when it fails.");
  addCommon(chk, *c);
  chk->callback([&ctx, c] { ctx.action = [&ctx, c] { calibrationCheck(ctx, *c); }; });

  auto e = std::make_shared<ErrorOptions>();
  CLI::App* er = app.add_subcommand(
      "calibration-error",
      "How far a description (global --device) is from a simulated unit's truth (--truth, e.g. "
      "an as-built unit): the encoder offset errors [arcsec], the static load G - tau_s against "
      "the truth's over random poses [N*m] (and its ratio to --nominal's), the tilt error, and "
      "the handle's drift with force on (gravity compensation only) and hands off [mm/s]. For "
      "the figures of docs/calibration.md.");
  er->add_option("--truth", e->truth, "The unit's true description")->required();
  er->add_option("--nominal", e->nominal, "The nominal description, for the ratio");
  er->add_option("--poses", e->poses, "Random poses")->check(integerIn(1, 1000000));
  er->add_option("--seed", e->seed, "Seed of the poses")->check(seedValue());
  er->add_option("--drift-seconds", e->drift_s, "Length of the drift run [s]")
      ->check(positiveUpTo(3600.0));
  er->callback([&ctx, e] { ctx.action = [&ctx, e] { calibrationError(ctx, *e); }; });

  auto a = std::make_shared<AsBuiltOptions>();
  CLI::App* ab = app.add_subcommand(
      "as-built",
      "Write an as-built unit of the global --device: encoder zeros off by up to --offset-deg, "
      "masses scaled by up to +-mass, wrist centres of mass moved by up to --com-mm, gravity "
      "tilted "
      "by up to --tilt-deg, friction on every joint; deterministic for a --seed. For tests and "
      "figures of the calibration (with --plant-device).");
  ab->add_option("--seed", a->seed, "Seed of the unit")->check(seedValue());
  ab->add_option("--offset-deg", a->spread.offset_deg, "Largest encoder zero offset [deg]")
      ->check(finiteIn(0.0, 30.0));
  ab->add_option("--mass", a->spread.mass, "Largest relative mass error (0.3: +-30 %)")
      ->check(finiteIn(0.0, 0.89));
  ab->add_option("--com-mm", a->spread.com_mm, "Largest wrist centre-of-mass shift per axis [mm]")
      ->check(finiteIn(0.0, 50.0));
  ab->add_option("--tilt-deg", a->spread.tilt_deg, "Largest mounting tilt [deg]")
      ->check(finiteIn(0.0, 30.0));
  ab->add_flag("--no-friction", a->no_friction, "No joint friction");
  ab->add_option("--out", a->out, "The unit's description to write")->required();
  ab->callback([&ctx, a] { ctx.action = [&ctx, a] { asBuilt(ctx, *a); }; });
}

}  // namespace hapticon::cli
