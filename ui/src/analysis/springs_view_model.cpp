// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/springs_view_model.hpp"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QSaveFile>
#include <QTextStream>
#include <algorithm>
#include <cmath>
#include <memory>

namespace hapticon::ui {

namespace {

constexpr double kMm = 1000.0;
constexpr double kDeg = 180.0 / core::kPi;
constexpr std::size_t kBins = 40;

HistogramSeries fill(const QString& name, const std::vector<double>& values, double hi) {
  HistogramSeries s;
  s.name = name;
  s.lo = 0.0;
  s.hi = hi;
  s.percent.assign(kBins, 0.0);
  if (values.empty()) return s;
  const double f = 100.0 / double(values.size());
  for (double v : values) {
    const auto b = std::size_t(v / hi * double(kBins));
    if (b >= kBins) {
      s.overflow_percent += f;
    } else {
      s.percent[b] += f;
    }
  }
  return s;
}

}  // namespace

SpringsViewModel::SpringsViewModel(QObject* parent) : QObject(parent) {
  settings_.samples = 50'000;
  settings_.seed = 1;
  settings_.keep = 50'000;
}

void SpringsViewModel::setSetPositionDegrees(int joint, double degrees) {
  if (joint >= 0 && joint < 3) settings_.set_position[joint] = degrees / kDeg;
}

double SpringsViewModel::setPositionDegrees(int joint) const {
  return joint >= 0 && joint < 3 ? settings_.set_position[joint] * kDeg : 0.0;
}

bool SpringsViewModel::run(const core::DeviceModel& model) {
  return runner_.start([this, model, s = settings_](core::AnalysisControl& control) {
    auto r = std::make_shared<core::SpringResult>(core::runSprings(model, s, &control));
    return AnalysisRunner::Commit([this, r] {
      result_ = std::move(*r);
      emit resultChanged();
    });
  });
}

HistogramPlot SpringsViewModel::residualHistogram(int joint) const {
  HistogramPlot p;
  p.title = QStringLiteral("Joint %1: gravity torque the motor carries").arg(joint + 1);
  p.x_title = QStringLiteral("|torque| [N\u00b7m]");
  if (!result_ || joint < 0 || joint > 2) return p;
  std::vector<double> without, with;
  without.reserve(result_->kept.size());
  with.reserve(result_->kept.size());
  double hi = 0.0;
  for (const core::SpringSample& s : result_->kept) {
    without.push_back(std::abs(s.gravity[joint]));
    with.push_back(std::abs(s.residual[joint]));
    hi = std::max({hi, without.back(), with.back()});
  }
  hi = hi > 0.0 ? hi * 1.0001 : 1.0;
  p.series.push_back(fill(QStringLiteral("without springs"), without, hi));
  p.series.push_back(fill(QStringLiteral("with fitted springs"), with, hi));
  return p;
}

std::vector<SpringsViewModel::JointRow> SpringsViewModel::jointRows() const {
  std::vector<JointRow> rows;
  if (!result_) return rows;
  const core::SpringResult& r = *result_;
  for (int i = 0; i < 3; ++i) {
    JointRow row;
    row.stiffness = r.stiffness[i];
    row.rest_angle_deg = r.rest_angle[i] * kDeg;
    row.preload = r.preload[i];
    row.max_without = r.max_without[i];
    row.max_with = r.max_with[i];
    row.rms_without = r.rms_without[i];
    row.rms_with = r.rms_with[i];
    row.mean_saved = r.mean_abs_without[i] - r.mean_abs_with[i];
    row.at_bound = r.at_bound[std::size_t(i)];
    rows.push_back(row);
  }
  return rows;
}

QString SpringsViewModel::summaryText() const {
  if (!result_) return QStringLiteral("No result yet.");
  const core::SpringResult& r = *result_;
  const double saved =
      r.rms_all_without > 0.0 ? 100.0 * (1.0 - r.rms_all_with / r.rms_all_without) : 0.0;
  return QStringLiteral(
             "%1 samples (seed %2), %3 valid%4. Set position q1..q3 = %5\u00b0, %6\u00b0, "
             "%7\u00b0. RMS gravity torque over the three joints: %8 N\u00b7m without springs, "
             "%9 N\u00b7m with them (%10 % saved). %11 s.")
      .arg(r.samples)
      .arg(r.settings.seed)
      .arg(r.valid)
      .arg(r.cancelled ? QStringLiteral(", CANCELLED (partial result)") : QString())
      .arg(r.settings.set_position[0] * kDeg, 0, 'f', 1)
      .arg(r.settings.set_position[1] * kDeg, 0, 'f', 1)
      .arg(r.settings.set_position[2] * kDeg, 0, 'f', 1)
      .arg(r.rms_all_without, 0, 'f', 3)
      .arg(r.rms_all_with, 0, 'f', 3)
      .arg(saved, 0, 'f', 0)
      .arg(r.seconds, 0, 'f', 2);
}

core::DeviceModel SpringsViewModel::sprungModel(const core::DeviceModel& base) const {
  core::DeviceModel m = base;
  if (result_) m.springs = result_->springs();
  m.springs.enabled = true;
  return m;
}

bool SpringsViewModel::isShippedReference(const QString& path) {
  const QFileInfo target(path);
  const QFileInfo reference(QString::fromStdString(core::referenceDevicePath()));
  if (!reference.exists()) return false;
  const QString a = target.exists() ? target.canonicalFilePath() : target.absoluteFilePath();
  return a == reference.canonicalFilePath();
}

QString SpringsViewModel::defaultSprungPath(const core::DeviceModel& base,
                                            const QString& fallback_dir) {
  QString dir = fallback_dir;
  QString stem = QStringLiteral("device");
  if (!base.source.empty()) {
    const QFileInfo source(QString::fromStdString(base.source));
    dir = source.absolutePath();
    stem = source.completeBaseName();
  }
  QString candidate = QDir(dir).filePath(stem + QStringLiteral("-springs.json"));
  for (int n = 2; QFileInfo::exists(candidate) && n < 1000; ++n) {
    candidate = QDir(dir).filePath(stem + QStringLiteral("-springs-%1.json").arg(n));
  }
  return candidate;
}

QString SpringsViewModel::writeSprungDescription(const core::DeviceModel& base,
                                                 const QString& path) const {
  if (!result_) return QStringLiteral("no spring fit to write (run the analysis first)");
  if (result_->cancelled) {
    return QStringLiteral("the spring fit was cancelled; run it to the end before writing it");
  }
  if (path.isEmpty()) return QStringLiteral("no file name given");
  if (isShippedReference(path)) {
    return QStringLiteral("'%1' is the shipped reference description; choose another file name")
        .arg(path);
  }
  QSaveFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Text)) {
    return QStringLiteral("cannot open '%1' for writing: %2").arg(path, file.errorString());
  }
  const std::string text = core::deviceModelToJson(sprungModel(base)) + "\n";
  if (file.write(text.data(), qint64(text.size())) != qint64(text.size()) || !file.commit()) {
    return QStringLiteral("writing '%1' failed: %2").arg(path, file.errorString());
  }
  return {};
}

QString SpringsViewModel::exportCsv(const QString& path) const {
  if (!result_) return QStringLiteral("no spring result to export (run the analysis first)");
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
    return QStringLiteral("cannot open '%1' for writing: %2").arg(path, file.errorString());
  }
  QTextStream out(&file);
  out.setRealNumberPrecision(9);
  out << kCsvHeader << '\n';
  for (const core::SpringSample& s : result_->kept) {
    for (int i = 0; i < 6; ++i)
      out << s.q[i] * kDeg << ',';
    for (int i = 0; i < 3; ++i)
      out << s.platform[i] * kMm << ',';
    for (int i = 0; i < 3; ++i)
      out << s.gravity[i] << ',';
    out << s.residual[0] << ',' << s.residual[1] << ',' << s.residual[2] << '\n';
  }
  out.flush();
  if (out.status() != QTextStream::Ok) return QStringLiteral("writing '%1' failed").arg(path);
  return {};
}

}  // namespace hapticon::ui
