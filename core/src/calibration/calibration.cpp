// SPDX-License-Identifier: MIT
// The calibration's identification (calibration.hpp).

#include "hapticon/core/calibration/calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

namespace {

using Json = nlohmann::json;
using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

constexpr int kHoldOutEvery = 5;      // every 5th pose is held out
// Stop samples used: contact force above this x push cap, a range both the ramp in and the ramp
// out cover (their friction and damping then cancel in the fit).
constexpr double kFitForceMin = 0.5;
constexpr double kRankTolerance = 1e-7;
constexpr int kRounds = 3;  // offsets <-> gravity refinement

double arcsec(double rad) {
  return rad * 180.0 / kPi * 3600.0;
}

// Least-squares line y = a + b x + h r through points whose r = ±1 says on which side of a
// hysteresis band (friction, damping) they lie; a is the line's value at x = 0 midway through
// the band. Returns false with fewer than 4 points or no spread in x.
struct Line {
  double a = 0.0, b = 0.0, h = 0.0, a_std = 0.0;
  int n = 0;
};
bool fitLine(const std::vector<double>& x, const std::vector<double>& y,
             const std::vector<double>& r, Line& out) {
  const int n = static_cast<int>(x.size());
  if (n < 4) return false;
  MatX A(n, 3);
  VecX b(n);
  for (int k = 0; k < n; ++k) {
    A(k, 0) = 1.0;
    A(k, 1) = x[static_cast<std::size_t>(k)];
    A(k, 2) = r[static_cast<std::size_t>(k)];
    b(k) = y[static_cast<std::size_t>(k)];
  }
  const Eigen::Matrix3d AtA = A.transpose() * A;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(AtA);
  if (lu.rank() < 3) {  // one side of the band only: a plain line
    Eigen::Matrix2d N = AtA.topLeftCorner<2, 2>();
    if (!(std::abs(N.determinant()) > 1e-300)) return false;
    const Eigen::Vector2d c = N.inverse() * (A.leftCols<2>().transpose() * b);
    out.a = c(0);
    out.b = c(1);
    out.h = 0.0;
    const double s2 = (b - A.leftCols<2>() * c).squaredNorm() / std::max(1, n - 2);
    out.a_std = std::sqrt(s2 * N.inverse()(0, 0));
  } else {
    const Eigen::Matrix3d inv = lu.inverse();
    const Eigen::Vector3d c = inv * (A.transpose() * b);
    out.a = c(0);
    out.b = c(1);
    out.h = c(2);
    const double s2 = (b - A * c).squaredNorm() / std::max(1, n - 3);
    out.a_std = std::sqrt(s2 * inv(0, 0));
  }
  out.n = n;
  return true;
}

// A rotation of the nominal gravity direction by (a, b) about two axes perpendicular to it.
Vec3 tiltedGravity(const Vec3& g_nom, double a, double b) {
  const Vec3 n = g_nom.normalized();
  Vec3 e1 = n.unitOrthogonal();
  Vec3 e2 = n.cross(e1);
  const Eigen::AngleAxisd r1(a, e1), r2(b, e2);
  return (r1 * r2) * g_nom;
}

struct PoseRow {
  Vec6 q = Vec6::Zero();
  Vec6 tau = Vec6::Zero();
  int pose = 0;
  int approach = 0;
  bool held_out = false;
};

// The linear problem at a fixed g: W (6N x P) over the active columns.
struct LinearFit {
  VecX pi;           // active parameters (physical, min change from nominal)
  VecX residual;     // y − W pi
  MatX W;
  VecX scale;        // column norms
  Eigen::JacobiSVD<MatX> svd;
  int rank = 0;
};

void buildRegressor(const DeviceModel& m, const Vec3& g, const std::vector<PoseRow>& rows,
                    const std::vector<int>& cols, MatX& W, VecX& y) {
  const int n = static_cast<int>(rows.size());
  W.setZero(6 * n, static_cast<int>(cols.size()));
  y.resize(6 * n);
  GravityRegressor Y;
  for (int k = 0; k < n; ++k) {
    if (gravityRegressor(m, g, rows[k].q, Y) != KinStatus::Ok) Y.setZero();
    for (std::size_t c = 0; c < cols.size(); ++c)
      W.block<6, 1>(6 * k, static_cast<int>(c)) = Y.col(cols[c]);
    y.segment<6>(6 * k) = rows[k].tau;
  }
}

void solveLinear(const DeviceModel& m, const Vec3& g, const std::vector<PoseRow>& rows,
                 const std::vector<int>& cols, const VecX& pi_nom, LinearFit& fit) {
  VecX y;
  buildRegressor(m, g, rows, cols, fit.W, y);
  const int p = static_cast<int>(cols.size());
  fit.scale.resize(p);
  for (int c = 0; c < p; ++c) {
    const double norm = fit.W.col(c).norm();
    fit.scale(c) = norm > 0.0 ? norm : 1.0;
  }
  const MatX Ws = fit.W * fit.scale.cwiseInverse().asDiagonal();
  fit.svd.compute(Ws, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VecX& s = fit.svd.singularValues();
  fit.rank = 0;
  for (int k = 0; k < s.size(); ++k)
    if (s(k) > kRankTolerance * s(0)) ++fit.rank;
  const int r = fit.rank;
  const VecX rhs = y - fit.W * pi_nom;
  const VecX dz = fit.svd.matrixV().leftCols(r) *
                  (s.head(r).cwiseInverse().asDiagonal() *
                   (fit.svd.matrixU().leftCols(r).transpose() * rhs));
  fit.pi = pi_nom + fit.scale.cwiseInverse().asDiagonal() * dz;
  fit.residual = y - fit.W * fit.pi;
}

GravityResult fitGravity(const DeviceModel& nominal, const DeviceModel& geometry,
                         const std::vector<PoseRow>& all_rows) {
  GravityResult res;
  std::vector<PoseRow> rows, held;
  for (const PoseRow& r : all_rows)
    (r.held_out ? held : rows).push_back(r);
  res.poses_fit = static_cast<int>(rows.size());
  res.poses_held_out = static_cast<int>(held.size());
  if (rows.size() < 10) return res;

  std::vector<int> cols;
  for (int c = 0; c < kGravityParams; ++c) {
    const bool spring = c >= kGpStiff;
    if (!spring || nominal.springs.enabled) cols.push_back(c);
  }
  const GravityVec pi_nom_full = gravityParameters(nominal);
  VecX pi_nom(static_cast<int>(cols.size()));
  for (std::size_t c = 0; c < cols.size(); ++c)
    pi_nom(static_cast<int>(c)) = pi_nom_full(cols[c]);

  // Gauss-Newton on the tilt (variable projection), numeric Jacobian of the projected residual.
  const Vec3 g_nom = nominal.gravity.g;
  double a = 0.0, b = 0.0;
  LinearFit fit;
  solveLinear(geometry, g_nom, rows, cols, pi_nom, fit);
  MatX J(fit.residual.size(), 2);
  const double h = 1e-6;
  for (int it = 0; it < 12; ++it) {
    const VecX r0 = fit.residual;
    for (int k = 0; k < 2; ++k) {
      LinearFit fp, fm;
      const double da = k == 0 ? h : 0.0, db = k == 1 ? h : 0.0;
      solveLinear(geometry, tiltedGravity(g_nom, a + da, b + db), rows, cols, pi_nom, fp);
      solveLinear(geometry, tiltedGravity(g_nom, a - da, b - db), rows, cols, pi_nom, fm);
      J.col(k) = (fp.residual - fm.residual) / (2.0 * h);
    }
    const Eigen::Matrix2d JtJ = J.transpose() * J;
    const Eigen::Vector2d step = JtJ.ldlt().solve(-J.transpose() * r0);
    if (!step.allFinite()) break;
    double lambda = 1.0;
    bool improved = false;
    for (int ls = 0; ls < 8; ++ls) {
      LinearFit trial;
      solveLinear(geometry, tiltedGravity(g_nom, a + lambda * step(0), b + lambda * step(1)), rows,
                  cols, pi_nom, trial);
      if (trial.residual.squaredNorm() <= r0.squaredNorm()) {
        a += lambda * step(0);
        b += lambda * step(1);
        fit = std::move(trial);
        improved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!improved || step.norm() * lambda < 1e-10) break;
  }
  res.g = tiltedGravity(g_nom, a, b);
  res.tilt_deg = radToDeg(std::acos(std::clamp(res.g.normalized().dot(g_nom.normalized()), -1.0, 1.0)));

  const int n_obs = static_cast<int>(fit.residual.size());
  const int r = fit.rank;
  const double dof = std::max(1, n_obs - r - 2);
  const double s2 = fit.residual.squaredNorm() / dof;
  res.rank = r;
  // Physical parameters and their standard deviations in the identifiable subspace.
  const MatX Vr = fit.svd.matrixV().leftCols(r);
  const VecX sr = fit.svd.singularValues().head(r);
  const MatX cov_s = Vr * sr.cwiseInverse().cwiseAbs2().asDiagonal() * Vr.transpose() * s2;
  const MatX proj = Vr * Vr.transpose();
  res.pi = pi_nom_full;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const int ci = static_cast<int>(c);
    const int p = cols[c];
    res.pi(p) = fit.pi(ci);
    res.estimated[static_cast<std::size_t>(p)] = true;
    res.pi_std(p) = std::sqrt(std::max(0.0, cov_s(ci, ci))) / fit.scale(ci);
    VecX e = VecX::Zero(static_cast<int>(cols.size()));
    e(ci) = 1.0;
    res.identifiable[static_cast<std::size_t>(p)] = (proj * e - e).norm() < 1e-6;
  }
  // Tilt standard deviation from the Jacobian of the projected residual.
  {
    const Eigen::Matrix2d JtJ = J.transpose() * J;
    const Eigen::Matrix2d cov = JtJ.inverse() * s2;
    res.tilt_std_deg = radToDeg(std::sqrt(std::max(0.0, cov(0, 0) + cov(1, 1))));
  }
  // Base parameters: rank-revealing QR of the scaled regressor.
  {
    const MatX Ws = fit.W * fit.scale.cwiseInverse().asDiagonal();
    Eigen::ColPivHouseholderQR<MatX> qr(Ws);
    qr.setThreshold(kRankTolerance);
    const int rq = static_cast<int>(qr.rank());
    const auto perm = qr.colsPermutation().indices();
    const MatX R = qr.matrixR().topLeftCorner(rq, static_cast<int>(cols.size()))
                       .triangularView<Eigen::Upper>();
    const MatX R11 = R.topLeftCorner(rq, rq);
    const MatX R12 = R.topRightCorner(rq, static_cast<int>(cols.size()) - rq);
    const MatX beta = R11.triangularView<Eigen::Upper>().solve(R12);  // scaled coordinates
    MatX WB(fit.W.rows(), rq);
    for (int k = 0; k < rq; ++k)
      WB.col(k) = fit.W.col(perm(k));
    const MatX covB = (WB.transpose() * WB).inverse() * s2;
    const Eigen::JacobiSVD<MatX> svdB(WB * fit.scale(perm.head(rq)).cwiseInverse().asDiagonal());
    const VecX sb = svdB.singularValues();
    res.condition_number = sb(0) / sb(sb.size() - 1);
    for (int k = 0; k < rq; ++k) {
      const int ck = perm(k);
      BaseParameter bp;
      bp.name = std::string(gravityParamName(cols[static_cast<std::size_t>(ck)]));
      double value = fit.pi(ck);
      for (int d = 0; d < beta.cols(); ++d) {
        const int cd = perm(rq + d);
        // In physical units: coefficient = beta (scaled) * scale_k / scale_d... W_d = W_k-combo.
        const double coeff = beta(k, d) * fit.scale(ck) / fit.scale(cd);
        if (std::abs(coeff) < 1e-9) continue;
        value += coeff * fit.pi(cd);
        char buf[64];
        std::snprintf(buf, sizeof buf, " %+.4g*", coeff);
        bp.name += buf;
        bp.name += gravityParamName(cols[static_cast<std::size_t>(cd)]);
      }
      bp.value = value;
      bp.std = std::sqrt(std::max(0.0, covB(k, k)));
      res.base.push_back(bp);
    }
  }
  // Residuals per joint, fit and held out.
  DeviceModel fitted = geometry;
  const bool springs = nominal.springs.enabled;
  applyGravityParameters(fitted, res.pi, res.g, springs);
  auto residualOf = [&](const PoseRow& row) {
    Vec7 q7 = Vec7::Zero();
    q7.head<6>() = row.q;
    return Vec6(row.tau - staticLoad(fitted, q7).head<6>());
  };
  Vec6 ss = Vec6::Zero(), sh = Vec6::Zero(), st = Vec6::Zero();
  for (const PoseRow& row : all_rows) {
    const Vec6 e = residualOf(row);
    res.residuals.push_back({row.pose, row.approach, row.held_out, e});
    (row.held_out ? sh : ss) += e.cwiseAbs2();
    if (!row.held_out) st += row.tau.cwiseAbs2();
  }
  res.residual_rms = (ss / std::max<std::size_t>(1, rows.size())).cwiseSqrt();
  res.holdout_rms = (sh / std::max<std::size_t>(1, held.size())).cwiseSqrt();
  res.torque_rms = (st / std::max<std::size_t>(1, rows.size())).cwiseSqrt();
  res.done = true;
  return res;
}

FrictionResult fitFriction(const CalibrationProgram& program) {
  FrictionResult res;
  const auto& sw = program.sweepSamples();
  const int n = program.sweepSampleCount();
  std::vector<std::pair<const SweepSample*, const SweepSample*>> pairs;
  for (int i = 0; i < n; ++i) {
    if (sw[i].direction != 1) continue;
    for (int j = 0; j < n; ++j)
      if (sw[j].direction == -1 && sw[j].level == sw[i].level && sw[j].samples > 0 &&
          sw[i].samples > 0)
        pairs.emplace_back(&sw[i], &sw[j]);
  }
  if (pairs.size() < 2) return res;
  for (int j = 0; j < kAllJoints; ++j) {
    MatX A(static_cast<int>(pairs.size()), 2);
    VecX y(static_cast<int>(pairs.size()));
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const double v = 0.5 * (pairs[k].first->qd(j) - pairs[k].second->qd(j));
      const double dt = 0.5 * (pairs[k].first->tau(j) - pairs[k].second->tau(j));
      A(static_cast<int>(k), 0) = v;
      A(static_cast<int>(k), 1) = v >= 0.0 ? 1.0 : -1.0;
      y(static_cast<int>(k)) = dt;
      if (k < 3) res.speeds[static_cast<std::size_t>(j)](static_cast<int>(k)) = std::abs(v);
    }
    Eigen::Vector2d x = A.colPivHouseholderQr().solve(y);
    // Friction is dissipative: a negative coefficient is fitted again as zero.
    if (x(1) < 0.0) {
      x(1) = 0.0;
      x(0) = std::max(0.0, A.col(0).dot(y) / A.col(0).squaredNorm());
    } else if (x(0) < 0.0) {
      x(0) = 0.0;
      x(1) = std::max(0.0, A.col(1).dot(y) / A.col(1).squaredNorm());
    }
    res.viscous(j) = x(0);
    res.coulomb(j) = x(1);
    res.residual(j) = std::sqrt((y - A * x).squaredNorm() / static_cast<double>(pairs.size()));
  }
  res.done = true;
  return res;
}

std::vector<PoseRow> poseRows(const CalibrationProgram& program, const Vec7& delta, bool check) {
  std::vector<PoseRow> rows;
  const auto& ps = program.poseSamples();
  for (int k = 0; k < program.poseSampleCount(); ++k) {
    const PoseSample& p = ps[static_cast<std::size_t>(k)];
    if (p.check != check || !p.still) continue;
    PoseRow r;
    r.q = (p.q - delta).head<6>();
    r.tau = p.tau.head<6>();
    r.pose = p.pose;
    r.approach = p.approach;
    r.held_out = !check && (p.pose % kHoldOutEvery) == kHoldOutEvery - 1;
    rows.push_back(r);
  }
  return rows;
}

Json vec(const Vec7& v, double scale = 1.0) {
  Json a = Json::array();
  for (int i = 0; i < v.size(); ++i)
    a.push_back(v(i) * scale);
  return a;
}

}  // namespace

OffsetResult fitStops(const DeviceModel& model, const CalibrationProgram& program,
                      const Vec7& delta) {
  OffsetResult res;
  const auto& ss = program.stopSamples();
  const Vec7 push_cap = model.motors.torque_limit * program.settings().push_fraction;
  std::array<Line, kAllJoints> lo{}, hi{};
  std::array<bool, kAllJoints> have_lo{}, have_hi{};
  for (int side : {-1, +1}) {
    for (int j = 0; j < kAllJoints; ++j) {
      std::vector<double> f, q, r;
      for (int k = 0; k < program.stopSampleCount(); ++k) {
        const StopSample& s = ss[static_cast<std::size_t>(k)];
        if (s.side != side) continue;
        const Vec7 qc = s.q - delta;
        const double load = staticLoad(model, qc)(j);
        const double force = side < 0 ? load - s.tau(j) : s.tau(j) - load;  // into the stop
        if (force < kFitForceMin * push_cap(j)) continue;
        f.push_back(force);
        q.push_back(s.q(j));  // the reading: the fit's intercept is the stop's reading
        r.push_back(s.ramp);
      }
      Line line;
      if (!fitLine(f, q, r, line)) continue;
      (side < 0 ? lo : hi)[static_cast<std::size_t>(j)] = line;
      (side < 0 ? have_lo : have_hi)[static_cast<std::size_t>(j)] = true;
      res.samples[static_cast<std::size_t>(j)] += line.n;
    }
  }
  res.done = true;
  for (int j = 0; j < kAllJoints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (!have_lo[u] || !have_hi[u]) {
      res.done = false;
      continue;
    }
    const double d_lo = lo[u].a - model.limits.lower(j);
    const double d_hi = hi[u].a - model.limits.upper(j);
    // The two stops see different encoder accuracy errors (a smooth function of the angle), so
    // their plain mean is the estimate; the fits' standard deviations give its statistical part.
    res.offset(j) = 0.5 * (d_lo + d_hi);
    res.offset_std(j) = 0.5 * std::hypot(lo[u].a_std, hi[u].a_std);
    res.lower_reading(j) = lo[u].a - res.offset(j);
    res.upper_reading(j) = hi[u].a - res.offset(j);
    res.stiffness_lower(j) = lo[u].b < 0.0 ? -1.0 / lo[u].b : 0.0;
    res.stiffness_upper(j) = hi[u].b > 0.0 ? 1.0 / hi[u].b : 0.0;
    res.range_error(j) = (hi[u].a - lo[u].a) - (model.limits.upper(j) - model.limits.lower(j));
  }
  return res;
}

CalibrationResult identifyCalibration(const DeviceModel& nominal, const CalibrationProgram& program) {
  CalibrationResult res;
  res.steps = program.settings().steps;
  res.duration_s = program.duration();
  res.calibrated = nominal;
  if (program.state() != ProgramState::Done) {
    res.failures.push_back(std::string("the calibration did not finish: ") + program.abortReason());
    return res;
  }
  const CalibrationSteps& st = res.steps;
  Vec7 delta = Vec7::Zero();
  DeviceModel current = nominal;
  for (int round = 0; round < kRounds; ++round) {
    if (st.homing) {
      res.offsets = fitStops(current, program, delta);
      if (res.offsets.done) delta = res.offsets.offset;
    }
    if (st.gravity) {
      res.gravity = fitGravity(nominal, nominal, poseRows(program, delta, false));
      if (res.gravity.done) {
        current = nominal;
        if (const char* why =
                applyGravityParameters(current, res.gravity.pi, res.gravity.g, nominal.springs.enabled))
          res.failures.push_back(std::string("gravity: ") + why);
      }
    }
    if (!st.homing || !st.gravity) break;  // nothing to refine
  }
  if (st.friction) res.friction = fitFriction(program);

  // Quality checks.
  const double accuracy = nominal.encoders.accuracy_arcsec * kPi / (180.0 * 3600.0);
  if (st.homing) {
    if (!res.offsets.done) {
      res.failures.push_back("homing: a joint has too few samples in contact with one of its stops");
    } else {
      for (int j = 0; j < kAllJoints; ++j) {
        char buf[200];
        if (std::abs(res.offsets.range_error(j)) > 2.0 * accuracy + degToRad(0.05)) {
          std::snprintf(buf, sizeof buf,
                        "homing: joint %d's stops are %.3f deg %s apart than its limits (allowed: "
                        "%.3f deg from the encoders' accuracy)",
                        j + 1, std::abs(radToDeg(res.offsets.range_error(j))),
                        res.offsets.range_error(j) > 0 ? "further" : "closer",
                        radToDeg(2.0 * accuracy + degToRad(0.05)));
          res.failures.push_back(buf);
        }
        if (res.offsets.offset_std(j) > degToRad(20.0 / 3600.0)) {
          std::snprintf(buf, sizeof buf, "homing: joint %d's offset is uncertain (std %.1f arcsec, "
                        "allowed 20)", j + 1, arcsec(res.offsets.offset_std(j)));
          res.failures.push_back(buf);
        }
      }
    }
  }
  if (st.gravity) {
    const GravityResult& g = res.gravity;
    if (!g.done) {
      res.failures.push_back("gravity: fewer than 10 poses settled (the device did not hold still)");
    } else {
      for (int j = 0; j < 6; ++j) {
        const double allowed = std::max(2e-3, 0.05 * g.torque_rms(j));
        if (g.holdout_rms(j) > allowed) {
          char buf[200];
          std::snprintf(buf, sizeof buf, "gravity: the held-out poses' residual on joint %d is %.2f "
                        "mN*m (allowed %.2f)", j + 1, g.holdout_rms(j) * 1e3, allowed * 1e3);
          res.failures.push_back(buf);
        }
      }
      if (g.tilt_deg > 15.0) res.failures.push_back("gravity: the identified tilt exceeds 15 deg");
    }
  }
  if (st.friction && !res.friction.done)
    res.failures.push_back("friction: the sweeps did not record both directions at two speeds");

  // The calibrated description.
  DeviceModel& cal = res.calibrated;
  if (st.homing && res.offsets.done) cal.encoders.zero_offset = nominal.encoders.zero_offset + delta;
  if (st.gravity && res.gravity.done) {
    DeviceModel tmp = cal;
    if (applyGravityParameters(tmp, res.gravity.pi, res.gravity.g, nominal.springs.enabled) == nullptr)
      cal = tmp;
  }
  if (st.friction && res.friction.done) {
    cal.friction.viscous = res.friction.viscous;
    cal.friction.coulomb = res.friction.coulomb;
  }
  Json prov;
  prov["steps"] = toString(st);
  prov["time_utc"] = [] { char b[32]; const std::time_t t = std::time(nullptr); std::tm u{}; gmtime_r(&t, &u); std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &u); return std::string(b); }();
  prov["seed"] = program.settings().seed;
  prov["duration_s"] = res.duration_s;
  prov["nominal"] = nominal.source.empty() ? nominal.name : nominal.source;
  if (st.homing && res.offsets.done) {
    prov["encoder_offset_std_deg"] = vec(res.offsets.offset_std, 180.0 / kPi);
    prov["stops"] = {{"lower_deg", vec(res.offsets.lower_reading, 180.0 / kPi)},
                     {"upper_deg", vec(res.offsets.upper_reading, 180.0 / kPi)}};
  }
  if (st.gravity && res.gravity.done) {
    Json gj;
    gj["poses_fit"] = res.gravity.poses_fit;
    gj["poses_held_out"] = res.gravity.poses_held_out;
    gj["condition_number"] = res.gravity.condition_number;
    gj["tilt_deg"] = res.gravity.tilt_deg;
    Json r = Json::array(), h = Json::array();
    for (int j = 0; j < 6; ++j) {
      r.push_back(res.gravity.residual_rms(j));
      h.push_back(res.gravity.holdout_rms(j));
    }
    gj["residual_rms_nm"] = r;
    gj["holdout_rms_nm"] = h;
    prov["gravity"] = gj;
  }
  cal.calibration.json = prov.dump();
  if (cal.name.find("(calibrated)") == std::string::npos) cal.name += " (calibrated)";
  cal.source.clear();
  return res;
}

CheckResult evaluateCheck(const DeviceModel& model, const CalibrationProgram& program) {
  CheckResult res;
  // Each pose's two approaches averaged: the static friction each one leaves in the holding
  // torque (of opposite signs) cancels.
  std::vector<PoseRow> rows;
  {
    const std::vector<PoseRow> all = poseRows(program, Vec7::Zero(), true);
    std::map<int, std::pair<PoseRow, int>> by_pose;
    for (const PoseRow& r : all) {
      auto [it, fresh] = by_pose.try_emplace(r.pose, r, 1);
      if (!fresh) {
        it->second.first.q += r.q;
        it->second.first.tau += r.tau;
        ++it->second.second;
      }
    }
    for (auto& [pose, acc] : by_pose) {
      acc.first.q /= acc.second;
      acc.first.tau /= acc.second;
      rows.push_back(acc.first);
    }
  }
  res.poses = static_cast<int>(rows.size());
  if (rows.empty()) {
    res.failures.push_back("check: no check pose settled");
    return res;
  }
  Vec7 sum2 = Vec7::Zero(), load2 = Vec7::Zero();
  double f2 = 0.0, n2 = 0.0;
  for (const PoseRow& row : rows) {
    Vec7 q7 = Vec7::Zero();
    q7.head<6>() = row.q;
    const Vec7 load = staticLoad(model, q7);
    Vec7 e = Vec7::Zero();
    e.head<6>() = row.tau - load.head<6>();
    sum2 += e.cwiseAbs2();
    load2 += load.cwiseAbs2();
    res.torque_max = res.torque_max.cwiseMax(e.cwiseAbs());
    Mat6 J;
    if (handleJacobian(model, row.q, J) == KinStatus::Ok) {
      // The wrench at the handle that the residual torque would be: J^T w = e.
      const Vec6 w = J.transpose().fullPivLu().solve(Vec6(e.head<6>()));
      const double f = w.head<3>().norm();
      f2 += f * f;
      n2 += w.tail<3>().squaredNorm();
      res.force_max = std::max(res.force_max, f);
    }
  }
  const double n = static_cast<double>(rows.size());
  res.torque_rms = (sum2 / n).cwiseSqrt();
  res.force_rms = std::sqrt(f2 / n);
  res.moment_rms = std::sqrt(n2 / n);
  const Vec7 load_rms = (load2 / n).cwiseSqrt();
  res.torque_tolerance = Vec7::Constant(1.5e-3) + 0.03 * load_rms;
  for (int j = 0; j < 6; ++j) {
    if (res.torque_rms(j) > res.torque_tolerance(j)) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "check: joint %d's residual holding torque is %.2f mN*m rms "
                    "(allowed %.2f)", j + 1, res.torque_rms(j) * 1e3, res.torque_tolerance(j) * 1e3);
      res.failures.push_back(buf);
    }
  }
  // The lower stops against the readings the calibration recorded (or the limits).
  if (program.settings().steps.check && program.stopSampleCount() > 0) {
    Vec7 expected = model.limits.lower;
    double tolerance = model.encoders.accuracy_arcsec * kPi / (180.0 * 3600.0) + degToRad(0.02);
    if (!model.calibration.json.empty()) {
      const Json prov = Json::parse(model.calibration.json, nullptr, false);
      if (prov.is_object() && prov.contains("stops") && prov["stops"].contains("lower_deg")) {
        const Json& lo = prov["stops"]["lower_deg"];
        for (int j = 0; j < kAllJoints && j < static_cast<int>(lo.size()); ++j)
          expected(j) = degToRad(lo[static_cast<std::size_t>(j)].get<double>());
        tolerance = degToRad(0.03);
      }
    }
    res.stop_tolerance = tolerance;
    // A quick stop fit: the same line fit as homing, lower side only.
    const auto& ss = program.stopSamples();
    const Vec7 push_cap = model.motors.torque_limit * program.settings().push_fraction;
    res.stops_checked = true;
    for (int j = 0; j < kAllJoints; ++j) {
      std::vector<double> f, q, r;
      for (int k = 0; k < program.stopSampleCount(); ++k) {
        const StopSample& s = ss[static_cast<std::size_t>(k)];
        if (s.side != -1) continue;
        const double force = staticLoad(model, s.q)(j) - s.tau(j);
        if (force < kFitForceMin * push_cap(j)) continue;
        f.push_back(force);
        q.push_back(s.q(j));
        r.push_back(s.ramp);
      }
      Line line;
      if (!fitLine(f, q, r, line)) {
        res.failures.push_back("check: joint " + std::to_string(j + 1) +
                               " has too few samples against its lower stop");
        continue;
      }
      res.stop_error(j) = line.a - expected(j);
      if (std::abs(res.stop_error(j)) > tolerance) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "check: joint %d's lower stop reads %.3f deg from where the "
                      "calibration found it (allowed %.3f): its encoder zero moved",
                      j + 1, radToDeg(res.stop_error(j)), radToDeg(tolerance));
        res.failures.push_back(buf);
      }
    }
  }
  res.done = true;
  res.passed = res.failures.empty();
  return res;
}

}  // namespace hapticon::core
