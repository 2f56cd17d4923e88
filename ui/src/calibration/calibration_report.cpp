// SPDX-License-Identifier: MIT
#include "hapticon/ui/calibration/calibration_report.hpp"

#include <QDateTime>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <algorithm>
#include <cmath>
#include <exception>

#include "hapticon/core/calibration/gravity_model.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;
constexpr double kRadToArcsec = kRadToDeg * 3600.0;

QString num(double v, int decimals) {
  return QString::number(v, 'f', decimals);
}

// Significant digits for parameters of mixed scale (kg·m, N·m/rad, ...).
QString sig(double v) {
  return QString::number(v, 'g', 5);
}

core::CalibrationSettings only(core::CalibrationSettings s, int step) {
  s.steps = core::CalibrationSteps{step == 0, step == 1, step == 2, step == 3};
  return s;
}

}  // namespace

double plannedCalibrationTime(const core::DeviceModel& model,
                              const core::CalibrationSettings& settings, double rate_hz,
                              QString* error) {
  try {
    const core::CalibrationProgram p(model, settings, rate_hz);
    return p.plannedDuration();
  } catch (const std::exception& e) {
    if (error != nullptr) *error = QString::fromUtf8(e.what());
    return -1.0;
  }
}

std::vector<CalibrationStepInfo> calibrationSteps(const core::DeviceModel& model,
                                                  const core::CalibrationSettings& settings,
                                                  double rate_hz) {
  std::vector<CalibrationStepInfo> out(4);
  out[0] = {QStringLiteral("homing"),
            QStringLiteral("Homing"),
            QStringLiteral("All 7 joints seek their lower stops, push into them with a torque ramp "
                           "up to %1 % of the motor limit, then the same at the upper stops: the "
                           "encoder zeros.")
                .arg(std::lround(100.0 * settings.push_fraction)),
            0.0,
            {}};
  out[1] = {QStringLiteral("gravity"),
            QStringLiteral("Gravity"),
            QStringLiteral("%1 static poses over the workspace, each approached from both sides "
                           "and held still: the gravity and spring parameters and the mounting "
                           "tilt (a fifth held out to validate).")
                .arg(settings.gravity_poses),
            0.0,
            {}};
  out[2] = {QStringLiteral("friction"),
            QStringLiteral("Friction"),
            QStringLiteral("Constant-speed sweeps along one path, forward and back, at three "
                           "speeds: viscous and Coulomb friction per joint."),
            0.0,
            {}};
  out[3] = {QStringLiteral("check"),
            QStringLiteral("Check"),
            QStringLiteral("Touches the lower stops and holds %1 new poses: the residual handle "
                           "force and joint torques of the description the engine runs (run it "
                           "alone, after Apply).")
                .arg(settings.check_poses),
            0.0,
            {}};
  for (int k = 0; k < 4; ++k) {
    auto& s = out[std::size_t(k)];
    s.planned_s = plannedCalibrationTime(model, only(settings, k), rate_hz, &s.error);
  }
  return out;
}

QString formatDuration(double seconds) {
  if (!(seconds >= 0.0)) return QStringLiteral("—");
  const long s = std::lround(seconds);
  if (s < 60) return QStringLiteral("%1 s").arg(s);
  return QStringLiteral("%1 min %2 s").arg(s / 60).arg(s % 60);
}

std::vector<CalibrationRow> calibrationRows(const core::DeviceModel& nominal,
                                            const core::CalibrationResult& r) {
  std::vector<CalibrationRow> rows;
  const core::DeviceModel& cal = r.calibrated;
  if (r.steps.homing && r.offsets.done) {
    for (int j = 0; j < core::kAllJoints; ++j) {
      const double v = cal.encoders.zero_offset(j) * kRadToDeg;
      rows.push_back(
          {QStringLiteral("Encoder zeros"), QStringLiteral("q%1 zero offset").arg(j + 1),
           num(nominal.encoders.zero_offset(j) * kRadToDeg, 4), num(v, 4),
           QStringLiteral("±%1 arcsec").arg(num(r.offsets.offset_std(j) * kRadToArcsec, 1)),
           QStringLiteral("deg"), v});
    }
  }
  if (r.steps.gravity && r.gravity.done) {
    const core::GravityResult& g = r.gravity;
    rows.push_back({QStringLiteral("Gravity"), QStringLiteral("mounting tilt"), num(0.0, 3),
                    num(g.tilt_deg, 3), QStringLiteral("±%1").arg(num(g.tilt_std_deg, 3)),
                    QStringLiteral("deg"), g.tilt_deg});
    const core::GravityVec pi_nom = core::gravityParameters(nominal);
    for (int k = 0; k < core::kGravityParams; ++k) {
      if (!g.estimated[std::size_t(k)]) continue;
      const std::string_view name = core::gravityParamName(k);
      const std::string_view unit = core::gravityParamUnit(k);
      QString param = QString::fromUtf8(name.data(), qsizetype(name.size()));
      if (!g.identifiable[std::size_t(k)]) param += QStringLiteral(" (in a combination)");
      rows.push_back({QStringLiteral("Gravity"), param, sig(pi_nom(k)), sig(g.pi(k)),
                      g.pi_std(k) > 0.0
                          ? QStringLiteral("±%1").arg(QString::number(g.pi_std(k), 'g', 2))
                          : QStringLiteral("—"),
                      QString::fromUtf8(unit.data(), qsizetype(unit.size())), g.pi(k)});
    }
  }
  if (r.steps.friction && r.friction.done) {
    for (int j = 0; j < core::kAllJoints; ++j) {
      rows.push_back({QStringLiteral("Friction"), QStringLiteral("q%1 viscous").arg(j + 1),
                      sig(nominal.friction.viscous(j)), sig(r.friction.viscous(j)),
                      QStringLiteral("—"), QStringLiteral("N·m·s/rad"), r.friction.viscous(j)});
      rows.push_back({QStringLiteral("Friction"), QStringLiteral("q%1 Coulomb").arg(j + 1),
                      sig(nominal.friction.coulomb(j)), sig(r.friction.coulomb(j)),
                      QStringLiteral("fit rms %1").arg(sig(r.friction.residual(j))),
                      QStringLiteral("N·m"), r.friction.coulomb(j)});
    }
  }
  return rows;
}

QStringList checkLines(const core::CheckResult& c) {
  QStringList out;
  if (!c.done) return out;
  out << (c.passed ? QStringLiteral("Check passed (%1 poses)").arg(c.poses)
                   : QStringLiteral("Check FAILED (%1 poses)").arg(c.poses));
  out << QStringLiteral("residual handle force: %1 N rms, %2 N max")
             .arg(num(c.force_rms, 3), num(c.force_max, 3));
  out << QStringLiteral("residual handle moment: %1 mN·m rms").arg(num(c.moment_rms * 1e3, 2));
  QStringList tau;
  for (int j = 0; j < core::kAllJoints; ++j)
    tau << QStringLiteral("q%1 %2/%3")
               .arg(j + 1)
               .arg(num(c.torque_rms(j) * 1e3, 1), num(c.torque_tolerance(j) * 1e3, 1));
  out << QStringLiteral("residual joint torque rms / tolerance [mN·m]: ") +
             tau.join(QStringLiteral(", "));
  if (c.stops_checked) {
    double worst = 0.0;
    for (int j = 0; j < core::kAllJoints; ++j)
      worst = std::max(worst, std::abs(c.stop_error(j)));
    out << QStringLiteral("lower stops: worst %1 arcsec from the calibration (tolerance %2)")
               .arg(num(worst * kRadToArcsec, 1), num(c.stop_tolerance * kRadToArcsec, 1));
  }
  return out;
}

CalibrationStatus calibrationStatus(const core::DeviceModel& model) {
  CalibrationStatus s;
  if (model.calibration.json.empty()) {
    s.summary = QStringLiteral("not calibrated (nominal values)");
    return s;
  }
  s.calibrated = true;
  const QJsonObject o =
      QJsonDocument::fromJson(QByteArray::fromStdString(model.calibration.json)).object();
  const QString time = o.value(QStringLiteral("time_utc")).toString();
  s.summary = time.isEmpty() ? QStringLiteral("calibrated (time not recorded)")
                             : QStringLiteral("calibrated %1").arg(time);
  if (o.contains(QStringLiteral("steps")))
    s.details << QStringLiteral("steps: ") + o.value(QStringLiteral("steps")).toString();
  if (!o.value(QStringLiteral("nominal")).toString().isEmpty())
    s.details << QStringLiteral("from: ") + o.value(QStringLiteral("nominal")).toString();
  if (o.contains(QStringLiteral("duration_s")))
    s.details << QStringLiteral("device time: ") +
                     formatDuration(o.value(QStringLiteral("duration_s")).toDouble());
  const QJsonObject g = o.value(QStringLiteral("gravity")).toObject();
  if (!g.isEmpty()) {
    double worst = 0.0;
    const QJsonArray holdout = g.value(QStringLiteral("holdout_rms_nm")).toArray();
    for (qsizetype k = 0; k < holdout.size(); ++k)
      worst = std::max(worst, holdout.at(k).toDouble());
    s.details << QStringLiteral("gravity: %1 poses, held-out residual ≤ %2 mN·m")
                     .arg(g.value(QStringLiteral("poses_fit")).toInt())
                     .arg(num(worst * 1e3, 2));
  }
  const QJsonObject c = o.value(QStringLiteral("check")).toObject();
  if (!c.isEmpty()) {
    s.has_check = true;
    s.check_passed = c.value(QStringLiteral("passed")).toBool();
    QString line = s.check_passed ? QStringLiteral("last check: passed")
                                  : QStringLiteral("last check: FAILED");
    if (c.contains(QStringLiteral("force_rms_n")))
      line += QStringLiteral(", residual force %1 N rms")
                  .arg(num(c.value(QStringLiteral("force_rms_n")).toDouble(), 3));
    if (c.contains(QStringLiteral("time_utc")))
      line += QStringLiteral(" (%1)").arg(c.value(QStringLiteral("time_utc")).toString());
    s.details << line;
  } else {
    s.details << QStringLiteral("last check: none recorded");
  }
  return s;
}

std::string withCheckRecorded(const std::string& provenance, const core::CheckResult& c) {
  QJsonObject o = QJsonDocument::fromJson(QByteArray::fromStdString(provenance)).object();
  QJsonObject check;
  check.insert(QStringLiteral("passed"), c.passed);
  check.insert(QStringLiteral("poses"), c.poses);
  check.insert(QStringLiteral("force_rms_n"), c.force_rms);
  check.insert(QStringLiteral("moment_rms_nm"), c.moment_rms);
  check.insert(QStringLiteral("time_utc"), QDateTime::currentDateTimeUtc().toString(Qt::ISODate));
  o.insert(QStringLiteral("check"), check);
  return QJsonDocument(o).toJson(QJsonDocument::Compact).toStdString();
}

}  // namespace hapticon::ui
