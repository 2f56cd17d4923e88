// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/workspace_view_model.hpp"

#include <QFile>
#include <QGuiApplication>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QSurfaceFormat>
#include <QTextStream>
#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace hapticon::ui {

namespace {

constexpr double kMm = 1000.0;
constexpr double kDeg = 180.0 / core::kPi;
constexpr double kProjectionCell = 0.003;  // [m] cell of the sample projections

const char* axisName(int axis) {
  static const char* const kNames[3] = {"x", "y", "z"};
  return kNames[axis];
}

// Mean of `value` per cell of the (u, v) projection of `points` [m], cells of `cell` [m].
template <typename Items, typename Pos, typename Val>
GridImage binMean(const Items& items, Pos pos, Val value, Plane plane, double cell) {
  GridImage g;
  const auto [au, av] = planeAxes(plane);
  g.u_title = QStringLiteral("%1 [mm]").arg(QLatin1String(axisName(au)));
  g.v_title = QStringLiteral("%1 [mm]").arg(QLatin1String(axisName(av)));
  if (items.empty()) return g;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (const auto& it : items) {
    const core::Vec3 p = pos(it);
    umin = std::min(umin, p[au]);
    umax = std::max(umax, p[au]);
    vmin = std::min(vmin, p[av]);
    vmax = std::max(vmax, p[av]);
  }
  g.cell = cell * kMm;
  g.u0 = std::floor(umin / cell) * cell * kMm;
  g.v0 = std::floor(vmin / cell) * cell * kMm;
  g.nu = int(std::floor(umax / cell) - std::floor(umin / cell)) + 1;
  g.nv = int(std::floor(vmax / cell) - std::floor(vmin / cell)) + 1;
  const std::size_t n = std::size_t(g.nu) * std::size_t(g.nv);
  std::vector<double> sum(n, 0.0);
  std::vector<std::uint32_t> count(n, 0);
  for (const auto& it : items) {
    const core::Vec3 p = pos(it);
    const int iu = std::clamp(int(std::floor((p[au] * kMm - g.u0) / g.cell)), 0, g.nu - 1);
    const int iv = std::clamp(int(std::floor((p[av] * kMm - g.v0) / g.cell)), 0, g.nv - 1);
    const std::size_t k = std::size_t(iv) * std::size_t(g.nu) + std::size_t(iu);
    sum[k] += value(it);
    ++count[k];
  }
  g.values.assign(n, std::nan(""));
  for (std::size_t k = 0; k < n; ++k) {
    if (count[k] > 0) g.values[k] = sum[k] / double(count[k]);
  }
  const auto [lo, hi] = g.finiteRange();
  g.lo = lo;
  g.hi = hi > lo ? hi : lo + 1.0;
  return g;
}

}  // namespace

std::array<int, 2> planeAxes(Plane plane) {
  switch (plane) {
    case Plane::XY:
      return {0, 1};
    case Plane::YZ:
      return {1, 2};
    case Plane::ZX:
      return {2, 0};
  }
  return {0, 1};
}

QString planeName(Plane plane) {
  const auto [u, v] = planeAxes(plane);
  return QStringLiteral("%1\u2013%2").arg(QLatin1String(axisName(u)), QLatin1String(axisName(v)));
}

bool openGlAvailable() {
  static const bool available = [] {
    if (QGuiApplication::instance() == nullptr) return false;
    const QString platform = QGuiApplication::platformName();
    if (platform == QStringLiteral("offscreen") || platform == QStringLiteral("minimal")) {
      return false;
    }
    QOpenGLContext context;
    if (!context.create() || !context.isValid()) return false;
    QOffscreenSurface surface;
    surface.setFormat(context.format());
    surface.create();
    if (!surface.isValid() || !context.makeCurrent(&surface)) return false;
    context.doneCurrent();
    const QSurfaceFormat f = context.format();
    return f.majorVersion() > 2 || (f.majorVersion() == 2 && f.minorVersion() >= 1) ||
           (context.isOpenGLES() && f.majorVersion() >= 2);
  }();
  return available;
}

WorkspaceViewModel::WorkspaceViewModel(QObject* parent) : QObject(parent) {
  settings_.samples = 200'000;
  settings_.seed = 1;
  settings_.keep = 100'000;
}

void WorkspaceViewModel::clear() {
  result_.reset();
  emit resultChanged();
}

bool WorkspaceViewModel::run(const core::DeviceModel& model) {
  return runner_.start([this, model, s = settings_](core::AnalysisControl& control) {
    auto r = std::make_shared<core::WorkspaceResult>(core::runWorkspace(model, s, &control));
    return AnalysisRunner::Commit([this, r] {
      result_ = std::move(*r);
      emit resultChanged();
    });
  });
}

GridImage WorkspaceViewModel::projection(Plane plane, CloudPoint point,
                                         ColourQuantity quantity) const {
  GridImage g;
  if (!result_) return g;
  if (quantity == ColourQuantity::Orientation) {
    const double cell = result_->settings.orientation_cell;
    g = binMean(
        result_->orientation, [](const core::OrientationCell& c) { return c.centre; },
        [](const core::OrientationCell& c) { return c.minRange() * kDeg; }, plane, cell);
    g.value_title = QStringLiteral("wrist range [\u00b0]");
    return g;
  }
  const bool handle = point == CloudPoint::Handle;
  g = binMean(
      result_->kept,
      [handle](const core::WorkspaceSample& s) { return handle ? s.handle : s.platform; },
      [](const core::WorkspaceSample& s) { return s.cond; }, plane, kProjectionCell);
  g.value_title = QStringLiteral("cond(J_d)");
  return g;
}

std::vector<Polyline> WorkspaceViewModel::requiredOutline(Plane plane, CloudPoint point) const {
  std::vector<Polyline> out;
  if (!result_) return out;
  const core::RequiredWorkspace& req = result_->settings.required;
  const double apex =
      (point == CloudPoint::Handle ? result_->handle : result_->platform).coverage.apex_z * kMm;
  const double rho = req.radius * kMm;
  const double h = req.height * kMm;
  const double beta = std::acos(std::clamp((rho - h) / rho, -1.0, 1.0));  // cap half-angle
  Polyline line;
  line.closed = true;
  line.label = req.shape == core::RegionShape::Sector ? QStringLiteral("required sector")
                                                      : QStringLiteral("required cap");
  constexpr int kSteps = 96;
  if (plane == Plane::XY) {
    const double radius = beta <= core::kPi / 2 ? rho * std::sin(beta) : rho;
    for (int i = 0; i < kSteps; ++i) {
      const double a = 2.0 * core::kPi * i / kSteps;
      line.points.emplace_back(radius * std::cos(a), radius * std::sin(a));
    }
    out.push_back(line);
    return out;
  }
  // Planes through the z axis: lateral coordinate s, axial coordinate z.
  auto add = [&](double s, double z) {
    if (plane == Plane::YZ) {
      line.points.emplace_back(s, z);
    } else {
      line.points.emplace_back(z, s);
    }
  };
  for (int i = 0; i <= kSteps; ++i) {
    const double phi = -beta + 2.0 * beta * i / kSteps;
    add(rho * std::sin(phi), apex + rho * std::cos(phi));
  }
  if (req.shape == core::RegionShape::Sector) add(0.0, apex);  // the cone's apex
  out.push_back(line);
  return out;
}

QString WorkspaceViewModel::coverageText(CloudPoint point) const {
  if (!result_) return {};
  const core::RequiredWorkspace& req = result_->settings.required;
  const core::CloudStats& cloud = point == CloudPoint::Handle ? result_->handle : result_->platform;
  const core::ReachEstimate& r = cloud.reach;
  const QString shape =
      req.shape == core::RegionShape::Sector ? QStringLiteral("sector") : QStringLiteral("cap");
  return QStringLiteral(
             "Required workspace: spherical %1, radius %2 mm, height %3 mm, axis +z, "
             "%4 %5 mm (%6 L). Covered by the %7: %8 \u00b1 %9 %")
      .arg(shape)
      .arg(req.radius * kMm, 0, 'f', 0)
      .arg(req.height * kMm, 0, 'f', 0)
      .arg(req.fit_apex ? QStringLiteral("apex placed for best coverage at z =")
                        : QStringLiteral("apex at z ="))
      .arg(cloud.coverage.apex_z * kMm, 0, 'f', 1)
      .arg(req.volume() * 1e3, 0, 'f', 2)
      .arg(point == CloudPoint::Handle ? QStringLiteral("handle") : QStringLiteral("platform"))
      .arg(r.coverage.value * 100.0, 0, 'f', 1)
      .arg(r.coverage.std_error * 100.0, 0, 'f', 1);
}

QString WorkspaceViewModel::volumeText(CloudPoint point) const {
  if (!result_) return {};
  const core::ReachEstimate& r =
      (point == CloudPoint::Handle ? result_->handle : result_->platform).reach;
  if (r.points == 0) return QStringLiteral("Volume: not estimated (the run was cancelled).");
  const core::ConvergenceCheck& c = r.volume_check;
  return QStringLiteral(
             "Volume %1 \u00b1 %2 L (hit-or-miss, %3 points; first half %4 \u00b1 %5 L: %6).")
      .arg(r.volume.value * 1e3, 0, 'f', 2)
      .arg(r.volume.std_error * 1e3, 0, 'f', 2)
      .arg(r.points)
      .arg(c.half.value * 1e3, 0, 'f', 2)
      .arg(c.half.std_error * 1e3, 0, 'f', 2)
      .arg(c.consistent && r.coverage_check.consistent
               ? QStringLiteral("converged")
               : QStringLiteral("NOT converged, use more points"));
}

QString WorkspaceViewModel::summaryText(CloudPoint point) const {
  if (!result_) return QStringLiteral("No result yet.");
  const core::WorkspaceResult& r = *result_;
  const core::CloudStats& c = point == CloudPoint::Handle ? r.handle : r.platform;
  const double rate = r.loop_seconds > 0.0 ? double(r.samples) / r.loop_seconds : 0.0;
  QString text =
      QStringLiteral("%1 samples (seed %2), %3 valid, %4 rejected (closure %5, singular %6)%7.\n")
          .arg(r.samples)
          .arg(r.settings.seed)
          .arg(r.valid)
          .arg(r.rejected_closure + r.rejected_limits + r.rejected_singular)
          .arg(r.rejected_closure + r.rejected_limits)
          .arg(r.rejected_singular)
          .arg(r.cancelled ? QStringLiteral(", CANCELLED (partial result)") : QString());
  if (!c.bbox.empty()) {
    text += QStringLiteral("Box x %1\u2026%2, y %3\u2026%4, z %5\u2026%6 mm. ")
                .arg(c.bbox.min.x() * kMm, 0, 'f', 1)
                .arg(c.bbox.max.x() * kMm, 0, 'f', 1)
                .arg(c.bbox.min.y() * kMm, 0, 'f', 1)
                .arg(c.bbox.max.y() * kMm, 0, 'f', 1)
                .arg(c.bbox.min.z() * kMm, 0, 'f', 1)
                .arg(c.bbox.max.z() * kMm, 0, 'f', 1);
  }
  text += volumeText(point);
  text += QStringLiteral(" %1 s, %2 M samples/s on %3 threads.")
              .arg(r.seconds, 0, 'f', 2)
              .arg(rate / 1e6, 0, 'f', 2)
              .arg(r.settings.threads);
  return text;
}

QString WorkspaceViewModel::exportCsv(const QString& path) const {
  if (!result_) return QStringLiteral("no workspace result to export (run the analysis first)");
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
    return QStringLiteral("cannot open '%1' for writing: %2").arg(path, file.errorString());
  }
  QTextStream out(&file);
  out.setRealNumberPrecision(9);
  out << kCsvHeader << '\n';
  for (const core::WorkspaceSample& s : result_->kept) {
    for (int i = 0; i < 6; ++i)
      out << s.q[i] * kDeg << ',';
    for (int i = 0; i < 3; ++i)
      out << s.platform[i] * kMm << ',';
    for (int i = 0; i < 3; ++i)
      out << s.handle[i] * kMm << ',';
    out << s.cond << '\n';
  }
  out.flush();
  if (out.status() != QTextStream::Ok || file.error() != QFile::NoError) {
    return QStringLiteral("writing '%1' failed: %2").arg(path, file.errorString());
  }
  return {};
}

std::vector<std::array<float, 3>> WorkspaceViewModel::cloudPoints(CloudPoint point,
                                                                  std::size_t max_points) const {
  std::vector<std::array<float, 3>> out;
  if (!result_ || max_points == 0) return out;
  const auto& kept = result_->kept;
  const std::size_t stride = std::max<std::size_t>(1, (kept.size() + max_points - 1) / max_points);
  out.reserve(kept.size() / stride + 1);
  for (std::size_t i = 0; i < kept.size(); i += stride) {
    const core::Vec3& p = point == CloudPoint::Handle ? kept[i].handle : kept[i].platform;
    out.push_back({float(p.x() * kMm), float(p.y() * kMm), float(p.z() * kMm)});
  }
  return out;
}

WorkspaceViewModel::CloudClasses WorkspaceViewModel::cloudClasses(CloudPoint point,
                                                                  ColourQuantity quantity,
                                                                  std::size_t max_points,
                                                                  int bins) const {
  CloudClasses out;
  out.value_title = quantity == ColourQuantity::Orientation ? QStringLiteral("wrist range [\u00b0]")
                                                            : QStringLiteral("cond(J_d)");
  if (!result_ || max_points == 0 || bins <= 0) return out;
  const bool orientation = quantity == ColourQuantity::Orientation;
  const bool handle = orientation || point == CloudPoint::Handle;
  // Orientation cells lie on a lattice of pitch `cell`: key a cell by its lattice coordinates
  // relative to the first cell's centre; a point belongs to the cell whose centre is nearest.
  const double cell = result_->settings.orientation_cell;
  const auto& cells = result_->orientation;
  std::unordered_map<std::uint64_t, double> range;
  const core::Vec3 origin = cells.empty() ? core::Vec3::Zero() : cells.front().centre;
  auto key = [&](const core::Vec3& x) {
    const core::Vec3 k = ((x - origin) / cell).array().round();
    auto part = [](double v) { return std::uint64_t(std::int64_t(v) + (1 << 20)) & 0x1fffff; };
    return (part(k.x()) << 42) | (part(k.y()) << 21) | part(k.z());
  };
  if (orientation) {
    range.reserve(cells.size());
    for (const core::OrientationCell& c : cells)
      range.emplace(key(c.centre), c.minRange() * kDeg);
  }
  const auto& kept = result_->kept;
  const std::size_t stride = std::max<std::size_t>(1, (kept.size() + max_points - 1) / max_points);
  std::vector<std::pair<std::array<float, 3>, double>> pts;
  pts.reserve(kept.size() / stride + 1);
  for (std::size_t i = 0; i < kept.size(); i += stride) {
    const core::Vec3& p = handle ? kept[i].handle : kept[i].platform;
    double v = kept[i].cond;
    if (orientation) {
      const auto it = range.find(key(p));
      if (it == range.end()) continue;  // outside the orientation map's box
      v = it->second;
    }
    pts.push_back({{float(p.x() * kMm), float(p.y() * kMm), float(p.z() * kMm)}, v});
  }
  if (pts.empty()) return out;
  out.lo = out.hi = pts.front().second;
  for (const auto& [p, v] : pts) {
    out.lo = std::min(out.lo, v);
    out.hi = std::max(out.hi, v);
  }
  out.points.assign(std::size_t(bins), {});
  const double width = (out.hi - out.lo) / double(bins);
  for (const auto& [p, v] : pts) {
    const int k = width > 0.0 ? std::min(bins - 1, int((v - out.lo) / width)) : 0;
    out.points[std::size_t(k)].push_back(p);
  }
  return out;
}

}  // namespace hapticon::ui
