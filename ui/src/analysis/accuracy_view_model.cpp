// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/accuracy_view_model.hpp"

#include <QFile>
#include <QTextStream>
#include <algorithm>
#include <cmath>
#include <memory>

namespace hapticon::ui {

namespace {

constexpr double kMm = 1000.0;
constexpr double kDeg = 180.0 / core::kPi;
constexpr double kArcsec = kDeg * 3600.0;

HistogramSeries series(const QString& name, const core::Histogram& h, double scale) {
  HistogramSeries s;
  s.name = name;
  s.lo = h.lo * scale;
  s.hi = h.hi * scale;
  double total = double(h.underflow + h.overflow);
  for (std::uint64_t c : h.counts)
    total += double(c);
  const double f = total > 0.0 ? 100.0 / total : 0.0;
  for (std::uint64_t c : h.counts)
    s.percent.push_back(double(c) * f);
  s.overflow_percent = double(h.overflow) * f;
  return s;
}

QString openError(const QString& path, const QFile& file) {
  return QStringLiteral("cannot open '%1' for writing: %2").arg(path, file.errorString());
}

}  // namespace

AccuracyViewModel::AccuracyViewModel(QObject* parent) : QObject(parent) {
  settings_.samples = 20'000;
  settings_.seed = 1;
  settings_.keep = 20'000;
}

void AccuracyViewModel::setEncoderArcsec(double arcsec) {
  settings_.encoder_error = arcsec / kArcsec;
}

double AccuracyViewModel::encoderArcsec() const {
  return settings_.encoder_error * kArcsec;
}

bool AccuracyViewModel::run(const core::DeviceModel& model) {
  return runner_.start([this, model, s = settings_](core::AnalysisControl& control) {
    auto r = std::make_shared<core::AccuracyResult>(core::runAccuracy(model, s, &control));
    return AnalysisRunner::Commit([this, r] {
      result_ = std::move(*r);
      emit resultChanged();
    });
  });
}

GridImage AccuracyViewModel::errorMap(int k) const {
  GridImage g;
  if (!result_ || k < 0 || k > 2) return g;
  static const char* const kAxis[3] = {"x", "y", "z"};
  const core::ErrorMap& m = result_->platform_maps[std::size_t(k)];
  g.u_title = QStringLiteral("%1 [mm]").arg(QLatin1String(kAxis[m.axis_u]));
  g.v_title = QStringLiteral("%1 [mm]").arg(QLatin1String(kAxis[m.axis_v]));
  g.value_title = QStringLiteral("mean |error| [mm]");
  g.u0 = m.u0 * kMm;
  g.v0 = m.v0 * kMm;
  g.cell = m.cell * kMm;
  g.nu = m.nu;
  g.nv = m.nv;
  g.values.assign(m.count.size(), std::nan(""));
  for (std::size_t i = 0; i < m.count.size(); ++i) {
    if (m.count[i] > 0) g.values[i] = m.mean_norm[i] * kMm;
  }
  double lo = 1e300, hi = -1e300;
  for (const core::ErrorMap& other : result_->platform_maps) {
    for (std::size_t i = 0; i < other.count.size(); ++i) {
      if (other.count[i] == 0) continue;
      lo = std::min(lo, other.mean_norm[i] * kMm);
      hi = std::max(hi, other.mean_norm[i] * kMm);
    }
  }
  if (lo > hi) {
    lo = 0.0;
    hi = 1.0;
  }
  g.lo = lo;
  g.hi = hi > lo ? hi : lo + 1e-6;
  return g;
}

HistogramPlot AccuracyViewModel::histogram() const {
  HistogramPlot p;
  p.title = QStringLiteral("Platform position error distribution (figure 5)");
  p.x_title = QStringLiteral("error [mm]");
  if (!result_) return p;
  p.series.push_back(series(QStringLiteral("|e_x|"), result_->platform_abs_hist[0], kMm));
  p.series.push_back(series(QStringLiteral("|e_y|"), result_->platform_abs_hist[1], kMm));
  p.series.push_back(series(QStringLiteral("|e_z|"), result_->platform_abs_hist[2], kMm));
  p.series.push_back(series(QStringLiteral("|e| (norm)"), result_->platform_norm_hist, kMm));
  return p;
}

HistogramPlot AccuracyViewModel::orientationHistogram() const {
  HistogramPlot p;
  p.title = QStringLiteral("Handle orientation error distribution");
  p.x_title = QStringLiteral("orientation error [\u2033]");
  if (!result_) return p;
  p.series.push_back(series(QStringLiteral("angle"), result_->orientation_hist, kArcsec));
  return p;
}

std::vector<Table1Row> AccuracyViewModel::table1() const {
  std::vector<Table1Row> rows{
      {QStringLiteral("Max. value of abs. err., mm"),
       {QStringLiteral("2.2"), QStringLiteral("2.2"), QStringLiteral("1.6")},
       {}},
      {QStringLiteral("Mean value of abs. err., mm"),
       {QStringLiteral("1.4"), QStringLiteral("1.3"), QStringLiteral("0.9")},
       {}},
      {QStringLiteral("STD of abs. err., mm"),
       {QStringLiteral("0.3"), QStringLiteral("0.2"), QStringLiteral("0.3")},
       {}},
      {QStringLiteral("Max. norm of err. vector, mm"), {QStringLiteral("2.5")}, {}},
      {QStringLiteral("Mean norm of err. vector, mm"), {QStringLiteral("1.8")}, {}},
      {QStringLiteral("STD of err. vector, mm"), {QStringLiteral("0.3")}, {}},
      {QStringLiteral("Orientation accuracy (max), \u2033"),
       {QStringLiteral("\u00b1450\u2033")},
       {}},
  };
  if (!result_) return rows;
  const core::ErrorStats& e = result_->platform;
  for (int i = 0; i < 3; ++i) {
    rows[0].ours.push_back(e.max_abs[i] * kMm);
    rows[1].ours.push_back(e.mean_abs[i] * kMm);
    rows[2].ours.push_back(e.std_abs[i] * kMm);
  }
  rows[3].ours = {e.norm_max * kMm};
  rows[4].ours = {e.norm_mean * kMm};
  rows[5].ours = {e.norm_std * kMm};
  rows[6].ours = {result_->orientation.max * kArcsec};
  return rows;
}

QString AccuracyViewModel::table1Note() {
  return QStringLiteral(
      "Paper: Table 1 of the DAAAM 2018 paper, for encoders of \u00b1150\u2033. Its text is "
      "garbled: column X prints 2.2 1.4 0.3 4, column Y 2.2 1.3 0.2 s 2.5 1.8 0.3 \u00b1450\u2033, "
      "column Z 1.6 0.9 0.3; the norm and orientation rows span the columns and are read as "
      "2.5 / 1.8 / 0.3 mm and \u00b1450\u2033 (the stray 4 and s are extraction debris; see "
      "docs/analysis-results.md). Ours: the platform, by Monte Carlo through the full forward "
      "kinematics with the settings on the left.");
}

QString AccuracyViewModel::summaryText() const {
  if (!result_) return QStringLiteral("No result yet.");
  const core::AccuracyResult& r = *result_;
  const double rate = r.loop_seconds > 0.0 ? double(r.samples) / r.loop_seconds : 0.0;
  return QStringLiteral(
             "%1 poses (seed %2, %3, \u00b1%4\u2033 per joint), %5 valid, %6 rejected%7. "
             "Handle: max |e| %8 mm, mean %9 mm. Orientation: max %10\u2033, mean %11\u2033, "
             "std %12\u2033. %13 s, %14 k poses/s.")
      .arg(r.samples)
      .arg(r.settings.seed)
      .arg(r.settings.mode == core::ErrorMode::Corners ? QStringLiteral("worst of 64 corners")
                                                       : QStringLiteral("uniform errors"))
      .arg(r.settings.encoder_error * kArcsec, 0, 'f', 0)
      .arg(r.valid)
      .arg(r.rejected)
      .arg(r.cancelled ? QStringLiteral(", CANCELLED (partial result)") : QString())
      .arg(r.handle.norm_max * kMm, 0, 'f', 3)
      .arg(r.handle.norm_mean * kMm, 0, 'f', 3)
      .arg(r.orientation.max * kArcsec, 0, 'f', 0)
      .arg(r.orientation.mean * kArcsec, 0, 'f', 0)
      .arg(r.orientation.std * kArcsec, 0, 'f', 0)
      .arg(r.seconds, 0, 'f', 2)
      .arg(rate / 1e3, 0, 'f', 1);
}

QString AccuracyViewModel::exportSamplesCsv(const QString& path) const {
  if (!result_) return QStringLiteral("no accuracy result to export (run the analysis first)");
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
    return openError(path, file);
  }
  QTextStream out(&file);
  out.setRealNumberPrecision(9);
  out << kSamplesHeader << '\n';
  for (const core::AccuracySample& a : result_->kept) {
    for (int i = 0; i < 6; ++i)
      out << a.q[i] * kDeg << ',';
    for (const core::Vec3* v : {&a.platform, &a.handle, &a.platform_error, &a.handle_error}) {
      for (int i = 0; i < 3; ++i)
        out << (*v)[i] * kMm << ',';
    }
    out << a.orientation_error * kArcsec << '\n';
  }
  out.flush();
  if (out.status() != QTextStream::Ok) return QStringLiteral("writing '%1' failed").arg(path);
  return {};
}

QString AccuracyViewModel::exportMapsCsv(const QString& path) const {
  if (!result_) return QStringLiteral("no accuracy result to export (run the analysis first)");
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
    return openError(path, file);
  }
  static const char* const kPlanes[3] = {"xy", "xz", "yz"};
  QTextStream out(&file);
  out.setRealNumberPrecision(9);
  out << kMapsHeader << '\n';
  for (std::size_t k = 0; k < 3; ++k) {
    const core::ErrorMap& m = result_->platform_maps[k];
    for (int iv = 0; iv < m.nv; ++iv) {
      for (int iu = 0; iu < m.nu; ++iu) {
        const std::size_t i = std::size_t(iv) * std::size_t(m.nu) + std::size_t(iu);
        if (m.count[i] == 0) continue;
        out << kPlanes[k] << ',' << (m.u0 + (iu + 0.5) * m.cell) * kMm << ','
            << (m.v0 + (iv + 0.5) * m.cell) * kMm << ',' << m.count[i] << ','
            << m.mean_norm[i] * kMm << ',' << m.max_norm[i] * kMm << '\n';
      }
    }
  }
  out.flush();
  if (out.status() != QTextStream::Ok) return QStringLiteral("writing '%1' failed").arg(path);
  return {};
}

}  // namespace hapticon::ui
