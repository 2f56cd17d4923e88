// SPDX-License-Identifier: MIT
// The calibration's motion (calibration_program.hpp): plan at construction, run on the worker.

#include "hapticon/core/calibration/calibration_program.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "hapticon/core/calibration/gravity_model.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

namespace {

constexpr double kStillSpeed = 2e-3;    // [rad/s]: Coulomb friction is then nearly off
constexpr double kStillError = 5e-3;    // [rad] (the pose recorded is the measured one)
constexpr double kStillFor = 0.08;      // [s]
constexpr double kMinSettle = 0.12;     // [s]
constexpr double kMinMove = 0.12;       // shortest move [s]
constexpr double kSettleTimeout = 3.0;  // [s]
constexpr double kRecord = 0.1;         // [s]
constexpr double kContactError = 5e-3;  // tracking error that, with the joint stopped, is contact [rad]
constexpr double kPushTime = 1.0;       // push ramp up and down [s]
constexpr double kPushSkip = 0.1;       // first part of a push not recorded [s]
constexpr double kPushStart = 0.3;      // ramp starts at this fraction of the push cap
constexpr double kStopSamplePeriod = 0.01;  // [s]
constexpr double kSweepAccel = 0.25;    // [s]
constexpr double kSweepSkip = 0.1;      // [s] after the acceleration, before recording
constexpr double kBandwidth = 2.0 * 3.14159265358979323846 * 12.0;  // PID [rad/s]
constexpr double kDamping = 0.9;
constexpr double kDeflectionMargin = degToRad(1.5);  // the box beyond the stop allowance [rad]

const char* const kPhaseHoming = "homing";
const char* const kPhaseGravity = "gravity";
const char* const kPhaseFriction = "friction";
const char* const kPhaseCheck = "check";

double smoothstep(double s) {  // cosine profile, 0 -> 1
  return 0.5 * (1.0 - std::cos(kPi * std::clamp(s, 0.0, 1.0)));
}

}  // namespace

CalibrationSteps parseCalibrationSteps(const std::string& list) {
  CalibrationSteps s{false, false, false, false};
  std::stringstream in(list);
  std::string token;
  bool any = false;
  while (std::getline(in, token, ',')) {
    if (token == "homing") {
      s.homing = true;
    } else if (token == "gravity") {
      s.gravity = true;
    } else if (token == "friction") {
      s.friction = true;
    } else if (token == "check") {
      s.check = true;
    } else {
      throw std::invalid_argument("unknown calibration step '" + token +
                                  "'; expected a comma-separated list of homing, gravity, "
                                  "friction, check");
    }
    any = true;
  }
  if (!any) throw std::invalid_argument("no calibration step given; expected e.g. homing,gravity");
  return s;
}

std::string toString(const CalibrationSteps& s) {
  std::string out;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!out.empty()) out += ',';
    out += name;
  };
  add(s.homing, "homing");
  add(s.gravity, "gravity");
  add(s.friction, "friction");
  add(s.check, "check");
  return out;
}

const char* validate(const CalibrationSettings& s) {
  if (!s.steps.homing && !s.steps.gravity && !s.steps.friction && !s.steps.check)
    return "no calibration step chosen";
  if (s.gravity_poses < 20 || s.gravity_poses > 60) return "gravity_poses must be in 20..60";
  if (s.check_poses < 3 || s.check_poses > 20) return "check_poses must be in 3..20";
  if (!(s.speed_cap > 0.0 && s.speed_cap <= 3.0)) return "speed_cap must be in (0, 3] rad/s";
  if (!(s.seek_speed > 0.0 && s.seek_speed <= 0.5)) return "seek_speed must be in (0, 0.5] rad/s";
  if (!(s.push_fraction > 0.0 && s.push_fraction <= 0.5)) return "push_fraction must be in (0, 0.5]";
  if (!(s.torque_fraction >= s.push_fraction && s.torque_fraction <= 1.0))
    return "torque_fraction must be in [push_fraction, 1]";
  if (!(s.offset_allowance_deg > 0.0 && s.offset_allowance_deg <= 10.0))
    return "offset_allowance_deg must be in (0, 10]";
  if (!(s.step_timeout >= 2.0 && s.step_timeout <= 60.0)) return "step_timeout must be in [2, 60] s";
  if (!(s.approach_deg > 0.0 && s.approach_deg <= 10.0)) return "approach_deg must be in (0, 10]";
  return nullptr;
}

CalibrationProgram::CalibrationProgram(const DeviceModel& model, const CalibrationSettings& settings,
                                       double rate_hz)
    : model_(model), settings_(settings), dt_(1.0 / rate_hz) {
  if (const char* why = validate(settings)) throw std::invalid_argument(why);
  if (!(rate_hz > 0.0)) throw std::invalid_argument("calibration: the rate must be positive");

  // Gains from the joint-space inertia at home: a critically damped PID of kBandwidth.
  Vec6 q0 = Vec6::Zero();
  if (computeInertia(model_, q0, ws_) != KinStatus::Ok)
    throw std::invalid_argument("calibration: the description's home pose is not valid");
  Vec7 inertia;
  for (int i = 0; i < 6; ++i)
    inertia(i) = ws_.terms.B(i, i);
  inertia(6) = model_.inertia.gripper_inertia + model_.inertia.motor_inertia;
  kp_ = inertia * kBandwidth * kBandwidth;
  kd_ = inertia * 2.0 * kDamping * kBandwidth;
  ki_ = kp_ * (kBandwidth / 3.0);

  tau_cap_ = model_.motors.torque_limit * settings_.torque_fraction;
  push_cap_ = model_.motors.torque_limit * settings_.push_fraction;
  speed_cap_ = Vec7::Constant(settings_.speed_cap);
  const double allowance = degToRad(settings_.offset_allowance_deg);
  box_lo_ = model_.limits.lower - Vec7::Constant(allowance + kDeflectionMargin);
  box_hi_ = model_.limits.upper + Vec7::Constant(allowance + kDeflectionMargin);
  home_ = (model_.limits.lower + model_.limits.upper) * 0.5;
  for (int i = 0; i < 6; ++i)  // joints 1-6 home at 0 where the range allows
    if (model_.limits.lower(i) < 0.0 && model_.limits.upper(i) > 0.0) home_(i) = 0.0;
  plan();
}

void CalibrationProgram::addMove(const Vec7& target, const char* phase) {
  Segment s;
  s.kind = Kind::Move;
  s.target = target;
  s.phase = phase;
  segments_.push_back(s);
}

void CalibrationProgram::addHold(const Vec7& target, int pose, int approach, bool check,
                                 const char* phase) {
  const Vec7 offset = Vec7::Constant(degToRad(settings_.approach_deg) * approach);
  addMove(target + offset, phase);
  addMove(target, phase);
  Segment s;
  s.kind = Kind::Hold;
  s.target = target;
  s.pose = pose;
  s.approach = approach;
  s.check = check;
  s.phase = phase;
  segments_.push_back(s);
}

void CalibrationProgram::addStops(int side, const char* phase) {
  Segment seek;
  seek.kind = Kind::Seek;
  seek.target = Vec7::Constant(side);
  seek.side = side;
  seek.phase = phase;
  segments_.push_back(seek);
  Segment push = seek;
  push.kind = Kind::Push;
  segments_.push_back(push);
}

void CalibrationProgram::plan() {
  std::mt19937_64 rng(settings_.seed * 0x9E3779B97F4A7C15ULL + 0x51ED2701ULL);
  const Vec7& lo = model_.limits.lower;
  const Vec7& hi = model_.limits.upper;
  auto randomPose = [&](std::mt19937_64& r) {
    for (int attempt = 0; attempt < 1000; ++attempt) {
      Vec7 p;
      for (int i = 0; i < kAllJoints; ++i) {
        const double span = hi(i) - lo(i);
        const double margin = i < 3 ? degToRad(12.0) : (i < 6 ? degToRad(20.0) : 0.2 * span);
        std::uniform_real_distribution<double> u(lo(i) + std::min(margin, 0.3 * span),
                                                 hi(i) - std::min(margin, 0.3 * span));
        p(i) = u(r);
      }
      DeltaState ds;
      if (deltaState(model_, p.head<3>(), ds) != KinStatus::Ok) continue;
      Singularity sg;
      if (deltaSingularity(model_, p.head<3>(), sg) != KinStatus::Ok || sg.cond_jd > 20.0) continue;
      return p;
    }
    throw std::invalid_argument("calibration: no valid pose found inside the joint limits");
  };
  // Visits poses in nearest-neighbour order from `from` (shorter moves).
  auto order = [](std::vector<Vec7> pts, Vec7 from) {
    std::vector<Vec7> out;
    while (!pts.empty()) {
      std::size_t best = 0;
      for (std::size_t k = 1; k < pts.size(); ++k)
        if ((pts[k] - from).cwiseAbs().maxCoeff() < (pts[best] - from).cwiseAbs().maxCoeff())
          best = k;
      from = pts[best];
      out.push_back(pts[best]);
      pts.erase(pts.begin() + static_cast<std::ptrdiff_t>(best));
    }
    return out;
  };

  std::vector<Vec7> poses;
  for (int k = 0; k < settings_.gravity_poses; ++k)
    poses.push_back(randomPose(rng));
  gravity_targets_ = order(poses, home_);
  std::mt19937_64 check_rng(settings_.seed * 0xD1B54A32D192ED03ULL + 0xC0FFEEULL);
  poses.clear();
  for (int k = 0; k < settings_.check_poses; ++k)
    poses.push_back(randomPose(check_rng));
  check_targets_ = order(poses, home_);

  // Friction path: about 1 rad of travel per joint (the gripper a third of its range), centred.
  for (int i = 0; i < kAllJoints; ++i) {
    const double mid = 0.5 * (lo(i) + hi(i));
    const double half = std::min(0.5, 0.3 * (hi(i) - lo(i)));
    sweep_a_(i) = (i < 6 ? home_(i) : mid) - half;
    sweep_b_(i) = (i < 6 ? home_(i) : mid) + half;
  }
  for (int i = 0; i < 3; ++i) {  // the delta around a mid-height pose
    sweep_a_(i) = degToRad(-15.0);
    sweep_b_(i) = degToRad(42.0);
  }

  const CalibrationSteps& st = settings_.steps;
  if (st.homing) {
    addMove(home_, kPhaseHoming);
    addStops(-1, kPhaseHoming);
    addMove(home_, kPhaseHoming);
    addStops(+1, kPhaseHoming);
    addMove(home_, kPhaseHoming);
  }
  if (st.gravity) {
    for (std::size_t k = 0; k < gravity_targets_.size(); ++k) {
      addHold(gravity_targets_[k], static_cast<int>(k), -1, false, kPhaseGravity);
      addHold(gravity_targets_[k], static_cast<int>(k), +1, false, kPhaseGravity);
    }
  }
  if (st.friction) {
    const std::array<double, 3> levels{0.35, 0.65, 1.0};
    for (std::size_t l = 0; l < levels.size(); ++l) {
      addMove(sweep_a_, kPhaseFriction);
      for (int dir : {+1, -1}) {
        Segment s;
        s.kind = Kind::Sweep;
        s.target = dir > 0 ? sweep_b_ : sweep_a_;
        s.speed = levels[l];
        s.level = static_cast<int>(l);
        s.direction = dir;
        s.phase = kPhaseFriction;
        segments_.push_back(s);
      }
    }
  }
  if (st.check) {
    addMove(home_, kPhaseCheck);
    addStops(-1, kPhaseCheck);
    addMove(home_, kPhaseCheck);
    for (std::size_t k = 0; k < check_targets_.size(); ++k) {
      addHold(check_targets_[k], static_cast<int>(k), -1, true, kPhaseCheck);
      addHold(check_targets_[k], static_cast<int>(k), +1, true, kPhaseCheck);
    }
  }
  addMove(home_, st.check ? kPhaseCheck : (st.friction ? kPhaseFriction : kPhaseGravity));

  // Record buffers and the planned duration.
  int pushes = 0, holds = 0, sweeps = 0;
  Vec7 at = home_;
  for (const Segment& s : segments_) {
    switch (s.kind) {
      case Kind::Move: {
        const double travel = (s.target - at).cwiseAbs().maxCoeff();
        planned_duration_ += std::max(kMinMove, 0.5 * kPi * travel / settings_.speed_cap);
        at = s.target;
        break;
      }
      case Kind::Hold:
        planned_duration_ += kMinSettle + kRecord + 0.1;
        ++holds;
        break;
      case Kind::Seek: {
        const Vec7& stop = s.side < 0 ? lo : hi;
        const double travel = (stop - at).cwiseAbs().maxCoeff();
        planned_duration_ += travel / settings_.speed_cap +
                             2.0 * degToRad(settings_.offset_allowance_deg) / settings_.seek_speed;
        at = stop;
        break;
      }
      case Kind::Push:
        planned_duration_ += kPushTime;
        ++pushes;
        break;
      case Kind::Sweep: {
        const double travel = (sweep_b_ - sweep_a_).cwiseAbs().maxCoeff();
        planned_duration_ += 2.0 * kSweepAccel + travel / (s.speed * settings_.speed_cap);
        at = s.target;
        ++sweeps;
        break;
      }
    }
  }
  stops_.resize(static_cast<std::size_t>(pushes) *
                static_cast<std::size_t>(std::ceil(kPushTime / kStopSamplePeriod) + 2));
  poses_.resize(static_cast<std::size_t>(holds));
  segment_start_.assign(segments_.size(), std::numeric_limits<double>::quiet_NaN());
  sweeps_.resize(static_cast<std::size_t>(sweeps));
}

Vec7 CalibrationProgram::feedForward(const Vec7& q) {
  return staticLoad(model_, q);
}

Vec7 CalibrationProgram::pid(const ProgramInput& in, const Vec7& ref, const Vec7& ref_rate,
                             const Vec7& ff) {
  const Vec7 e = ref - in.q;
  integral_ += e * dt_;
  // Anti-windup: the integral alone never asks for more than half the cap.
  for (int i = 0; i < kAllJoints; ++i) {
    const double lim = 0.5 * tau_cap_(i) / std::max(ki_(i), 1e-12);
    integral_(i) = std::clamp(integral_(i), -lim, lim);
  }
  return ff + kp_.cwiseProduct(e) + kd_.cwiseProduct(ref_rate - in.qd) +
         ki_.cwiseProduct(integral_);
}

bool CalibrationProgram::finish(const char* reason) {
  setAbortReason(reason);
  setState(ProgramState::Aborted);
  setPhase("aborted");
  return false;
}

void CalibrationProgram::abort(const char* reason) {
  if (state() == ProgramState::Done || state() == ProgramState::Aborted) return;
  finish(reason);
}

bool CalibrationProgram::guard(const ProgramInput& in) {
  if (!in.q.allFinite()) return finish("calibration: a joint angle is not finite");
  for (int i = 0; i < kAllJoints; ++i) {
    if (in.q(i) < box_lo_(i) || in.q(i) > box_hi_(i))
      return finish("calibration: a joint left the calibration's joint box");
    if (in.qd_valid && std::abs(in.qd(i)) > 2.0 * settings_.speed_cap)
      return finish("calibration: a joint moved faster than twice the calibration's speed cap");
  }
  return true;
}

void CalibrationProgram::beginSegment(const ProgramInput& in) {
  const Segment& s = segments_[seg_];
  seg_t0_ = in.t;
  segment_start_[seg_] = in.t;
  seg_from_ = ref_;
  recording_ = false;
  still_since_ = -1.0;
  hold_n_ = 0;
  hold_q_sum_.setZero();
  hold_tau_sum_.setZero();
  hold_qd_sum_.setZero();
  hold_speed_max_ = 0.0;
  decim_ = 0;
  setPhase(s.phase);
  switch (s.kind) {
    case Kind::Move: {
      const double travel = (s.target - seg_from_).cwiseAbs().maxCoeff();
      seg_len_ = std::max(kMinMove, 0.5 * kPi * travel / settings_.speed_cap);
      break;
    }
    case Kind::Sweep: {
      const double travel = (s.target - seg_from_).cwiseAbs().maxCoeff();
      seg_len_ = 2.0 * kSweepAccel + travel / (s.speed * settings_.speed_cap) - kSweepAccel;
      break;
    }
    case Kind::Seek:
      contact_.fill(false);
      break;
    case Kind::Hold:
    case Kind::Push:
      seg_len_ = 0.0;
      break;
  }
}

ProgramState CalibrationProgram::step(const ProgramInput& in, Vec7& tau) {
  tau.setZero();
  const ProgramState st = state();
  if (st == ProgramState::Done || st == ProgramState::Aborted) return st;
  if (!started_) {
    started_ = true;
    t_start_ = in.t;
    ref_ = in.q;
    integral_.setZero();
    setState(ProgramState::Running);
    beginSegment(in);
  }
  t_end_ = in.t;
  auto fail = [&](const char* reason) {
    tau.setZero();
    finish(reason);
    return state();
  };
  if (!guard(in)) return fail(abortReason());

  const Segment& s = segments_[seg_];
  const double ts = in.t - seg_t0_;
  bool done = false;
  Vec7 ref_rate = Vec7::Zero();
  switch (s.kind) {
    case Kind::Move: {
      const double sn = ts / seg_len_;
      ref_ = seg_from_ + (s.target - seg_from_) * smoothstep(sn);
      if (sn < 1.0)
        ref_rate = (s.target - seg_from_) * (0.5 * kPi / seg_len_ * std::sin(kPi * sn));
      tau = pid(in, ref_, ref_rate, feedForward(in.q));
      done = sn >= 1.0;
      break;
    }
    case Kind::Hold: {
      ref_ = s.target;
      tau = pid(in, ref_, Vec7::Zero(), feedForward(in.q));
      // Still: joints 1-6 (the gripper carries no gravity load, and its friction makes it creep)
      // moved less than kStillSpeed on average since the window began, judged on the measured
      // angles (an estimate's rate noise at rest would hide stillness) and near the target.
      if (!recording_) {
        const bool near = (in.q - s.target).head<6>().cwiseAbs().maxCoeff() < kStillError;
        const double moved = (in.q - still_q_).head<6>().cwiseAbs().maxCoeff();
        const double allowed = kStillSpeed * std::max(in.t - still_since_, 0.0) + 2e-5;
        if (!near || still_since_ < 0.0 || moved > allowed) {
          still_since_ = near ? in.t : -1.0;
          still_q_ = in.q;
        }
        const bool settled = still_since_ >= 0.0 && in.t - still_since_ >= kStillFor &&
                             ts >= kMinSettle;
        if (settled || ts >= kSettleTimeout) {
          recording_ = true;
          record_t0_ = in.t;
          poses_[static_cast<std::size_t>(n_poses_)].still = settled;
        }
      }
      if (recording_) {
        hold_q_sum_ += in.q;
        hold_tau_sum_ += tau;
        hold_speed_max_ = std::max(hold_speed_max_, in.qd.cwiseAbs().maxCoeff());
        ++hold_n_;
        if (in.t - record_t0_ >= kRecord) {
          PoseSample& p = poses_[static_cast<std::size_t>(n_poses_)];
          p.pose = s.pose;
          p.approach = s.approach;
          p.check = s.check;
          p.target = s.target;
          p.q = hold_q_sum_ / hold_n_;
          p.tau = hold_tau_sum_ / hold_n_;
          p.speed_max = hold_speed_max_;
          ++n_poses_;
          done = true;
        }
      }
      break;
    }
    case Kind::Seek: {
      const Vec7& nominal = s.side < 0 ? model_.limits.lower : model_.limits.upper;
      const double allowance = degToRad(settings_.offset_allowance_deg);
      bool all = true;
      const Vec7 ff = feedForward(in.q);
      Vec7 out = pid(in, ref_, Vec7::Zero(), ff);
      for (int i = 0; i < kAllJoints; ++i) {
        const double d = s.target(i);
        if (contact_[static_cast<std::size_t>(i)]) {  // rest lightly against the stop
          out(i) = ff(i) + d * kPushStart * push_cap_(i) - kd_(i) * in.qd(i);
          continue;
        }
        all = false;
        const double to_stop = (nominal(i) - ref_(i)) * d;  // > 0 before the nominal stop
        const double v = to_stop > allowance ? settings_.speed_cap : settings_.seek_speed;
        ref_(i) += d * v * dt_;
        const double e = (ref_(i) - in.q(i)) * d;
        if (e > kContactError && std::abs(in.qd(i)) < 0.5 * settings_.seek_speed &&
            to_stop < allowance) {
          contact_[static_cast<std::size_t>(i)] = true;
          continue;
        }
        if (-to_stop > allowance + degToRad(0.5))
          return fail("calibration: a joint found no stop within the offset allowance of its limit");
        out(i) = ff(i) + kp_(i) * (ref_(i) - in.q(i)) + kd_(i) * (d * v - in.qd(i)) +
                 ki_(i) * integral_(i);
      }
      tau = out;
      done = all;
      if (ts > settings_.step_timeout + 4.0)
        return fail("calibration: seeking the stops timed out");
      break;
    }
    case Kind::Push: {
      const double sn = std::clamp(ts / kPushTime, 0.0, 1.0);
      const double ramp = sn < 0.5 ? 2.0 * sn : 2.0 * (1.0 - sn);  // 0 -> 1 -> 0
      const double level = kPushStart + (1.0 - kPushStart) * ramp;
      const Vec7 ff = feedForward(in.q);
      for (int i = 0; i < kAllJoints; ++i)
        tau(i) = ff(i) + s.target(i) * level * push_cap_(i) - kd_(i) * in.qd(i);
      if (ts >= kPushSkip && ++decim_ >= static_cast<int>(std::lround(kStopSamplePeriod / dt_))) {
        decim_ = 0;
        if (n_stops_ < static_cast<int>(stops_.size())) {
          StopSample& ss = stops_[static_cast<std::size_t>(n_stops_++)];
          ss.side = s.side;
          ss.ramp = sn < 0.5 ? 1 : -1;
          ss.q = in.q;
          ss.tau = tau;
        }
      }
      done = sn >= 1.0;
      if (done) {
        ref_ = in.q;  // the next move starts where the joints are
        integral_.setZero();
      }
      break;
    }
    case Kind::Sweep: {
      // Trapezoidal speed: accelerate over kSweepAccel, constant, decelerate.
      const Vec7 delta = s.target - seg_from_;
      const double T = seg_len_ + kSweepAccel;  // total time
      const double vmax = 1.0 / (T - kSweepAccel);  // path speed (fraction per second)
      double frac = 0.0, rate = 0.0;
      if (ts < kSweepAccel) {
        rate = vmax * ts / kSweepAccel;
        frac = 0.5 * vmax * ts * ts / kSweepAccel;
      } else if (ts < T - kSweepAccel) {
        rate = vmax;
        frac = 0.5 * vmax * kSweepAccel + vmax * (ts - kSweepAccel);
      } else {
        const double r = std::max(0.0, T - ts);
        rate = vmax * r / kSweepAccel;
        frac = 1.0 - 0.5 * vmax * r * r / kSweepAccel;
      }
      ref_ = seg_from_ + delta * std::min(frac, 1.0);
      ref_rate = delta * rate;
      tau = pid(in, ref_, ref_rate, feedForward(in.q));
      if (ts >= kSweepAccel + kSweepSkip && ts <= T - kSweepAccel - kSweepSkip) {
        hold_q_sum_ += in.q;
        hold_qd_sum_ += in.qd;
        hold_tau_sum_ += tau;
        ++hold_n_;
      }
      done = ts >= T;
      if (done) {
        SweepSample& w = sweeps_[static_cast<std::size_t>(n_sweeps_++)];
        w.level = s.level;
        w.direction = s.direction;
        w.samples = hold_n_;
        if (hold_n_ > 0) {
          w.q = hold_q_sum_ / hold_n_;
          w.qd = hold_qd_sum_ / hold_n_;
          w.tau = hold_tau_sum_ / hold_n_;
        }
        ref_ = s.target;
      }
      break;
    }
  }
  if (s.kind != Kind::Seek && ts > std::max(settings_.step_timeout, seg_len_ + 2.0)) {
    return fail("calibration: a step timed out");
  }
  for (int i = 0; i < kAllJoints; ++i)
    tau(i) = std::clamp(tau(i), -tau_cap_(i), tau_cap_(i));
  if (!tau.allFinite()) {
    return fail("calibration: the commanded torque is not finite");
  }
  last_tau_ = tau;
  if (done) {
    ++seg_;
    setProgress(static_cast<double>(seg_) / static_cast<double>(segments_.size()));
    if (seg_ >= segments_.size()) {
      setState(ProgramState::Done);
      setPhase("done");
      return ProgramState::Done;
    }
    beginSegment(in);
  }
  return ProgramState::Running;
}

}  // namespace hapticon::core
