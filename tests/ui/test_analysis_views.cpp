// SPDX-License-Identifier: MIT
// The Workspace, Accuracy and Springs tabs: view models against independent calls of core with
// the same settings, cancel and progress, the no-OpenGL fallback, Table 1, the springs write,
// CSV export and each tab's screenshot. Offscreen (the 3D test also runs under xvfb-run, see
// tests/CMakeLists.txt, with HAPTICON_EXPECT_OPENGL=1).
#include <gtest/gtest.h>

#include <QAction>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFontMetrics>
#include <QImage>
#include <QLabel>
#include <QPushButton>
#include <QSet>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTextStream>
#include <QToolButton>
#include <cmath>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/analysis/accuracy_panel.hpp"
#include "hapticon/ui/analysis/accuracy_view_model.hpp"
#include "hapticon/ui/analysis/analysis_plots.hpp"
#include "hapticon/ui/analysis/springs_panel.hpp"
#include "hapticon/ui/analysis/springs_view_model.hpp"
#include "hapticon/ui/analysis/workspace_panel.hpp"
#include "hapticon/ui/analysis/workspace_view_model.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/shell/console.hpp"
#include "hapticon/ui/shell/emergency_stop.hpp"
#include "hapticon/ui/shell/panel_busy.hpp"
#include "modal_probe.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

constexpr int kWaitMs = 60000;

const core::DeviceModel& model() {
  static const core::DeviceModel m = core::referenceDevice();
  return m;
}

// Waits for the runner to finish; returns the `cancelled` argument of finished().
bool waitFinished(AnalysisRunner& runner, QSignalSpy& spy) {
  if (spy.isEmpty()) {
    EXPECT_TRUE(spy.wait(kWaitMs));
  }
  EXPECT_FALSE(runner.busy());
  EXPECT_EQ(spy.count(), 1);
  return spy.isEmpty() ? false : spy.takeFirst().at(0).toBool();
}

int countLines(const QString& path, QString* header) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) return -1;
  QTextStream in(&f);
  int n = 0;
  while (!in.atEnd()) {
    const QString line = in.readLine();
    if (n == 0 && header) *header = line;
    ++n;
  }
  return n;
}

core::WorkspaceSettings smallWorkspace() {
  core::WorkspaceSettings s;
  s.samples = 30'000;
  s.seed = 7;
  s.threads = 2;
  s.keep = 4'000;
  s.voxel = 0.01;
  s.reach_points = 20'000;
  return s;
}

TEST(WorkspaceViewModel, ResultEqualsAnIndependentCoreRunAndProgressReachesOne) {
  test::qtApp();
  WorkspaceViewModel vm;
  vm.settings() = smallWorkspace();
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  QSignalSpy progress(&vm.runner(), &AnalysisRunner::progressChanged);
  ASSERT_TRUE(vm.run(model()));
  EXPECT_TRUE(vm.busy());
  EXPECT_FALSE(vm.run(model())) << "a second run while busy must be refused";
  EXPECT_FALSE(waitFinished(vm.runner(), finished));
  ASSERT_TRUE(vm.result().has_value());
  const core::WorkspaceResult direct = core::runWorkspace(model(), smallWorkspace());
  const core::WorkspaceResult& r = *vm.result();
  EXPECT_EQ(r.samples, direct.samples);
  EXPECT_EQ(r.valid, direct.valid);
  EXPECT_EQ(r.platform.voxels, direct.platform.voxels);
  EXPECT_EQ(r.handle.voxels, direct.handle.voxels);
  EXPECT_DOUBLE_EQ(r.platform.reach.coverage.value, direct.platform.reach.coverage.value);
  EXPECT_DOUBLE_EQ(r.handle.reach.volume.value, direct.handle.reach.volume.value);
  EXPECT_DOUBLE_EQ(r.platform.coverage.apex_z, direct.platform.coverage.apex_z);
  EXPECT_TRUE(r.platform.bbox.min.isApprox(direct.platform.bbox.min));
  EXPECT_TRUE(r.platform.bbox.max.isApprox(direct.platform.bbox.max));
  ASSERT_EQ(r.kept.size(), direct.kept.size());
  EXPECT_TRUE(r.kept.back().handle.isApprox(direct.kept.back().handle));
  EXPECT_DOUBLE_EQ(vm.progress(), 1.0);
  ASSERT_FALSE(progress.isEmpty());
  EXPECT_DOUBLE_EQ(progress.last().at(0).toDouble(), 1.0);

  // Projections: in mm, every kept platform point falls in a non-empty cell.
  const GridImage xy = vm.projection(Plane::XY, CloudPoint::Platform, ColourQuantity::Condition);
  ASSERT_FALSE(xy.empty());
  EXPECT_EQ(xy.u_title, QStringLiteral("x [mm]"));
  EXPECT_EQ(xy.value_title, QStringLiteral("cond(J_d)"));
  const core::Vec3 p = r.kept.front().platform * 1000.0;
  const int iu = int((p.x() - xy.u0) / xy.cell), iv = int((p.y() - xy.v0) / xy.cell);
  EXPECT_TRUE(std::isfinite(xy.at(iu, iv)));
  EXPECT_GE(xy.lo, 1.0);
  const GridImage zx = vm.projection(Plane::ZX, CloudPoint::Handle, ColourQuantity::Orientation);
  ASSERT_FALSE(zx.empty());
  EXPECT_EQ(zx.u_title, QStringLiteral("z [mm]"));
  EXPECT_GT(zx.hi, 0.0);
  EXPECT_LE(zx.hi, 180.0 + 1e-9);

  // The outline: in the x-y plane a circle of the cap's base radius; in y-z through the apex.
  const auto circle = vm.requiredOutline(Plane::XY, CloudPoint::Platform);
  ASSERT_EQ(circle.size(), 1U);
  const double rho = 280.0, h = 130.0;
  const double base = rho * std::sin(std::acos((rho - h) / rho));
  EXPECT_NEAR(std::hypot(circle[0].points[5].first, circle[0].points[5].second), base, 1e-9);
  const auto side = vm.requiredOutline(Plane::YZ, CloudPoint::Platform);
  EXPECT_NEAR(side[0].points.back().second, r.platform.coverage.apex_z * 1000.0, 1e-9);
  EXPECT_TRUE(vm.coverageText(CloudPoint::Platform)
                  .contains(QString::number(r.platform.reach.coverage.value * 100.0, 'f', 1)));
  EXPECT_TRUE(vm.summaryText(CloudPoint::Platform)
                  .contains(QString::number(r.platform.reach.volume.value * 1e3, 'f', 2)));
  // Evenly strided: at most the limit, and more than half of it.
  const std::size_t shown = vm.cloudPoints(CloudPoint::Platform, 1000).size();
  EXPECT_LE(shown, 1000U);
  EXPECT_GT(shown, 500U);
}

TEST(WorkspaceViewModel, CancelStopsARunEarly) {
  test::qtApp();
  WorkspaceViewModel vm;
  vm.settings() = smallWorkspace();
  vm.settings().samples = 2'000'000'000;
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  QSignalSpy progress(&vm.runner(), &AnalysisRunner::progressChanged);
  ASSERT_TRUE(vm.run(model()));
  ASSERT_TRUE(QTest::qWaitFor([&] { return vm.progress() > 0.0; }, kWaitMs));
  vm.cancel();
  EXPECT_TRUE(waitFinished(vm.runner(), finished));
  ASSERT_TRUE(vm.result().has_value());
  EXPECT_TRUE(vm.result()->cancelled);
  EXPECT_LT(vm.result()->samples, vm.settings().samples);
  EXPECT_LT(vm.progress(), 1.0);
  EXPECT_TRUE(vm.summaryText(CloudPoint::Platform).contains(QStringLiteral("CANCELLED")));
}

TEST(WorkspaceViewModel, CsvExportWritesTheHeaderAndOneRowPerKeptSample) {
  test::qtApp();
  WorkspaceViewModel vm;
  QTemporaryDir dir;
  EXPECT_FALSE(vm.exportCsv(dir.filePath(QStringLiteral("none.csv"))).isEmpty());
  vm.settings() = smallWorkspace();
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(vm.run(model()));
  waitFinished(vm.runner(), finished);
  const QString path = dir.filePath(QStringLiteral("w.csv"));
  ASSERT_EQ(vm.exportCsv(path), QString());
  QString header;
  EXPECT_EQ(countLines(path, &header), int(vm.result()->kept.size()) + 1);
  EXPECT_EQ(header, QString::fromLatin1(WorkspaceViewModel::kCsvHeader));
  EXPECT_FALSE(vm.exportCsv(dir.filePath(QStringLiteral("no/such/dir/w.csv"))).isEmpty());
}

// The 3D cloud's colour classes against the kept samples directly: every strided point is in
// exactly one class, the class of its value by the stated edges; the orientation value is found
// by a linear search for the cell whose cube holds the handle point.
TEST(WorkspaceViewModel, CloudClassesSplitThePointsByTheirValue) {
  test::qtApp();
  WorkspaceViewModel vm;
  EXPECT_EQ(vm.cloudClasses(CloudPoint::Platform, ColourQuantity::Condition, 100, 8).total(), 0U);
  vm.settings() = smallWorkspace();
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(vm.run(model()));
  waitFinished(vm.runner(), finished);
  const core::WorkspaceResult& r = *vm.result();
  const std::size_t max_points = 1'000, stride = (r.kept.size() + max_points - 1) / max_points;
  const int bins = 8;

  auto check = [&](ColourQuantity q, CloudPoint point, auto value) {
    const WorkspaceViewModel::CloudClasses c = vm.cloudClasses(point, q, max_points, bins);
    ASSERT_EQ(c.points.size(), std::size_t(bins));
    std::vector<std::pair<core::Vec3, double>> expected;
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < r.kept.size(); i += stride) {
      const double v = value(r.kept[i]);
      if (!std::isfinite(v)) continue;
      const bool handle = q == ColourQuantity::Orientation || point == CloudPoint::Handle;
      expected.push_back({(handle ? r.kept[i].handle : r.kept[i].platform) * 1000.0, v});
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    ASSERT_GT(expected.size(), 500U);
    EXPECT_EQ(c.total(), expected.size());
    EXPECT_DOUBLE_EQ(c.lo, lo);
    EXPECT_DOUBLE_EQ(c.hi, hi);
    std::vector<std::size_t> next(bins, 0);
    for (const auto& [p, v] : expected) {
      int k = 0;
      while (k < bins - 1 && v >= lo + (hi - lo) * double(k + 1) / bins)
        ++k;
      ASSERT_LT(next[std::size_t(k)], c.points[std::size_t(k)].size());
      const auto& got = c.points[std::size_t(k)][next[std::size_t(k)]++];
      EXPECT_NEAR(got[0], p.x(), 1e-3);
      EXPECT_NEAR(got[1], p.y(), 1e-3);
      EXPECT_NEAR(got[2], p.z(), 1e-3);
    }
    EXPECT_GT(c.points.front().size(), 0U);
    EXPECT_GT(c.points.back().size(), 0U);
  };
  check(ColourQuantity::Condition, CloudPoint::Platform,
        [](const core::WorkspaceSample& s) { return s.cond; });
  const double half = 0.5 * r.settings.orientation_cell;
  check(ColourQuantity::Orientation, CloudPoint::Platform, [&](const core::WorkspaceSample& s) {
    for (const core::OrientationCell& cell : r.orientation) {
      if (((s.handle - cell.centre).cwiseAbs().array() <= half).all()) {
        return cell.minRange() * 180.0 / 3.14159265358979323846;
      }
    }
    return std::nan("");
  });
  EXPECT_EQ(vm.cloudClasses(CloudPoint::Handle, ColourQuantity::Orientation, 10, 8).value_title,
            QStringLiteral("wrist range [\u00b0]"));
}

TEST(WorkspaceViewModel, BadSettingsFailWithTheCoreMessage) {
  test::qtApp();
  WorkspaceViewModel vm;
  vm.settings() = smallWorkspace();
  vm.settings().voxel = -1.0;
  QSignalSpy failed(&vm.runner(), &AnalysisRunner::failed);
  ASSERT_TRUE(vm.run(model()));
  ASSERT_TRUE(failed.wait(kWaitMs));
  EXPECT_FALSE(vm.busy());
  EXPECT_FALSE(vm.result().has_value());
  EXPECT_TRUE(failed.first().at(0).toString().contains(QStringLiteral("voxel")))
      << failed.first().at(0).toString().toStdString();
}

// Offscreen: the 2D fallback and the notice. Under xvfb-run (HAPTICON_EXPECT_OPENGL=1): the 3D
// point cloud, with at most 100 000 points.
TEST(WorkspacePanel3d, ThreeDViewWhereOpenGlWorksElseTheNoticeAndNoCrash) {
  test::qtApp();
  const bool expect_gl = qEnvironmentVariableIntValue("HAPTICON_EXPECT_OPENGL") == 1;
  if (expect_gl) {
    EXPECT_TRUE(openGlAvailable()) << "platform " << QGuiApplication::platformName().toStdString();
  }
  if (QGuiApplication::platformName() == QStringLiteral("offscreen")) {
    EXPECT_FALSE(openGlAvailable());
  }
  DeviceSession session(model());
  WorkspacePanel panel(session);
  panel.samplesBox()->setValue(30'000);
  panel.resize(1200, 800);
  panel.show();  // first show starts the quick run
  EXPECT_TRUE(isPanelBusy(&panel));
  ASSERT_TRUE(QTest::qWaitFor([&] { return !isPanelBusy(&panel); }, kWaitMs));
  ASSERT_TRUE(panel.viewModel().result().has_value());
  EXPECT_EQ(panel.viewModel().result()->samples, 30'000U);
  for (int i = 0; i < 3; ++i)
    EXPECT_FALSE(panel.projectionView(i)->image().empty());
  EXPECT_TRUE(panel.coverageLabel()->text().contains(QStringLiteral("%")));
  EXPECT_EQ(panel.has3d(), openGlAvailable());
  if (panel.has3d()) {
    EXPECT_FALSE(qobject_cast<QLabel*>(panel.view3d()));
    EXPECT_EQ(panel.shown3dPoints(), int(panel.viewModel().result()->kept.size()));
  } else {
    auto* notice = qobject_cast<QLabel*>(panel.view3d());
    ASSERT_NE(notice, nullptr);
    EXPECT_EQ(notice->text(), QString::fromLatin1(kNo3dNotice));
    EXPECT_TRUE(notice->isVisible());
    EXPECT_EQ(panel.shown3dPoints(), 0);
  }
  // Switching the colour quantity and the point set redraws without trouble.
  panel.colourBox()->setCurrentIndex(1);
  panel.pointBox()->setCurrentIndex(1);
  EXPECT_EQ(panel.projectionView(0)->image().value_title, QStringLiteral("wrist range [\u00b0]"));
  QTemporaryDir dir;
  const QString png = dir.filePath(QStringLiteral("w.png"));
  ASSERT_EQ(panel.exportPng(png), QString());
  QImage image;
  ASSERT_TRUE(image.load(png, "PNG"));
  EXPECT_GT(image.width(), 400);
  if (panel.has3d()) {
    // The 3D slot of the export holds the graph's rendering, not the blank a grab of an OpenGL
    // window gives: many distinct colours (points in eight classes, axes, labels, shading).
    const qreal dpr = image.devicePixelRatio();
    const QRect slot(panel.view3d()->mapTo(panel.viewsArea(), QPoint(0, 0)) * dpr,
                     panel.view3d()->size() * dpr);
    ASSERT_TRUE(image.rect().contains(slot));
    QSet<QRgb> colours;
    for (int y = slot.top(); y <= slot.bottom(); y += 2) {
      for (int x = slot.left(); x <= slot.right(); x += 2)
        colours.insert(image.pixel(x, y));
    }
    EXPECT_GT(colours.size(), 50) << "the 3D slot of the PNG looks blank";
    ASSERT_NE(panel.legend3d(), nullptr);
    EXPECT_TRUE(panel.legend3d()->text().contains(QStringLiteral("wrist range")));
  }
}

core::AccuracySettings smallAccuracy() {
  core::AccuracySettings s;
  s.samples = 4'000;
  s.seed = 3;
  s.threads = 2;
  s.keep = 1'000;
  return s;
}

TEST(AccuracyViewModel, Table1HasThePapersFiguresAndOursFromAnIndependentRun) {
  test::qtApp();
  AccuracyViewModel vm;
  const std::vector<Table1Row> before = vm.table1();
  ASSERT_EQ(before.size(), 7U);
  EXPECT_EQ(before[0].paper, (QStringList{"2.2", "2.2", "1.6"}));
  EXPECT_EQ(before[1].paper, (QStringList{"1.4", "1.3", "0.9"}));
  EXPECT_EQ(before[2].paper, (QStringList{"0.3", "0.2", "0.3"}));
  EXPECT_EQ(before[3].paper, QStringList{"2.5"});
  EXPECT_EQ(before[4].paper, QStringList{"1.8"});
  EXPECT_EQ(before[5].paper, QStringList{"0.3"});
  EXPECT_EQ(before[6].paper, QStringList{QStringLiteral("\u00b1450\u2033")});
  EXPECT_TRUE(before[0].ours.empty());

  vm.settings() = smallAccuracy();
  EXPECT_NEAR(vm.encoderArcsec(), 150.0, 1e-9);
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(vm.run(model()));
  EXPECT_FALSE(waitFinished(vm.runner(), finished));
  EXPECT_DOUBLE_EQ(vm.progress(), 1.0);
  const core::AccuracyResult direct = core::runAccuracy(model(), smallAccuracy());
  const std::vector<Table1Row> rows = vm.table1();
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(rows[0].ours[std::size_t(i)], direct.platform.max_abs[i] * 1000.0);
    EXPECT_DOUBLE_EQ(rows[1].ours[std::size_t(i)], direct.platform.mean_abs[i] * 1000.0);
    EXPECT_DOUBLE_EQ(rows[2].ours[std::size_t(i)], direct.platform.std_abs[i] * 1000.0);
  }
  EXPECT_DOUBLE_EQ(rows[3].ours[0], direct.platform.norm_max * 1000.0);
  EXPECT_DOUBLE_EQ(rows[4].ours[0], direct.platform.norm_mean * 1000.0);
  EXPECT_DOUBLE_EQ(rows[5].ours[0], direct.platform.norm_std * 1000.0);
  EXPECT_NEAR(rows[6].ours[0], direct.orientation.max * 180.0 / core::kPi * 3600.0, 1e-9);

  // Maps: one shared colour range over the three planes; histograms: x, y, z and the norm.
  for (int k = 0; k < 3; ++k) {
    const GridImage m = vm.errorMap(k);
    ASSERT_FALSE(m.empty());
    const auto [lo, hi] = m.finiteRange();
    EXPECT_GE(lo, m.lo - 1e-12);
    EXPECT_LE(hi, m.hi + 1e-12);
    EXPECT_EQ(m.lo, vm.errorMap(0).lo);
    EXPECT_EQ(m.value_title, QStringLiteral("mean |error| [mm]"));
  }
  const HistogramPlot h = vm.histogram();
  ASSERT_EQ(h.series.size(), 4U);
  double total = h.series[3].overflow_percent;
  for (double v : h.series[3].percent)
    total += v;
  EXPECT_NEAR(total, 100.0, 1e-9);

  QTemporaryDir dir;
  const QString samples = dir.filePath(QStringLiteral("a.csv"));
  const QString maps = dir.filePath(QStringLiteral("m.csv"));
  ASSERT_EQ(vm.exportSamplesCsv(samples), QString());
  ASSERT_EQ(vm.exportMapsCsv(maps), QString());
  QString header;
  EXPECT_EQ(countLines(samples, &header), int(direct.kept.size()) + 1);
  EXPECT_EQ(header, QString::fromLatin1(AccuracyViewModel::kSamplesHeader));
  int cells = 0;
  for (const core::ErrorMap& m : direct.platform_maps) {
    for (std::uint64_t c : m.count)
      cells += c > 0 ? 1 : 0;
  }
  EXPECT_EQ(countLines(maps, &header), cells + 1);
  EXPECT_EQ(header, QString::fromLatin1(AccuracyViewModel::kMapsHeader));
}

TEST(AccuracyViewModel, CancelAndCornersMode) {
  test::qtApp();
  AccuracyViewModel vm;
  vm.settings() = smallAccuracy();
  vm.settings().samples = 500'000'000;
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(vm.run(model()));
  ASSERT_TRUE(QTest::qWaitFor([&] { return vm.progress() > 0.0; }, kWaitMs));
  vm.cancel();
  EXPECT_TRUE(waitFinished(vm.runner(), finished));
  EXPECT_TRUE(vm.result()->cancelled);

  vm.settings() = smallAccuracy();
  vm.settings().samples = 500;
  vm.settings().mode = core::ErrorMode::Corners;
  vm.setEncoderArcsec(1800.0);
  ASSERT_TRUE(vm.run(model()));
  EXPECT_FALSE(waitFinished(vm.runner(), finished));
  core::AccuracySettings s = vm.settings();
  const core::AccuracyResult direct = core::runAccuracy(model(), s);
  EXPECT_DOUBLE_EQ(vm.table1()[3].ours[0], direct.platform.norm_max * 1000.0);
  EXPECT_TRUE(vm.summaryText().contains(QStringLiteral("1800")));
}

TEST(AccuracyPanel, TableShowsPaperAndOurs) {
  test::qtApp();
  DeviceSession session(model());
  AccuracyPanel panel(session);
  panel.viewModel().settings() = smallAccuracy();
  QSignalSpy finished(&panel.viewModel().runner(), &AnalysisRunner::finished);
  // startRun copies the widgets' values: the defaults give 20 000 poses at ±150″.
  ASSERT_TRUE(panel.startRun());
  waitFinished(panel.viewModel().runner(), finished);
  EXPECT_EQ(panel.viewModel().result()->samples, 20'000U);
  QTableWidget* t = panel.table();
  EXPECT_EQ(t->item(0, 1)->text(), QStringLiteral("2.2"));
  EXPECT_EQ(t->item(0, 3)->text(), QStringLiteral("1.6"));
  EXPECT_EQ(t->item(6, 1)->text(), QStringLiteral("\u00b1450\u2033"));
  EXPECT_EQ(t->columnSpan(3, 1), 3);
  EXPECT_EQ(t->item(0, 4)->text(),
            QString::number(panel.viewModel().result()->platform.max_abs.x() * 1000.0, 'f', 3));
}

// The summary under the settings wraps over several lines and is shown whole (it was clipped to
// its first line): its height fits its text at its width, inside the settings column.
TEST(AccuracyPanel, SummaryIsShownWhole) {
  test::qtApp();
  DeviceSession session(model());
  AccuracyPanel panel(session);
  panel.viewModel().settings() = smallAccuracy();
  panel.resize(1400, 800);
  QSignalSpy finished(&panel.viewModel().runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(panel.startRun());
  waitFinished(panel.viewModel().runner(), finished);
  panel.show();
  QCoreApplication::processEvents();
  const QList<QLabel*> labels = panel.findChildren<QLabel*>();
  const QString text = panel.viewModel().summaryText();
  QLabel* summary = nullptr;
  for (QLabel* l : labels) {
    if (l->text() == text) summary = l;
  }
  ASSERT_NE(summary, nullptr);
  const QFontMetrics fm(summary->font());
  const int lines_needed =
      fm.boundingRect(QRect(0, 0, summary->width(), 100000), Qt::TextWordWrap, text).height() /
      fm.lineSpacing();
  EXPECT_GE(lines_needed, 3);
  EXPECT_GE(summary->height(), lines_needed * fm.lineSpacing());
}

core::SpringSettings smallSprings() {
  core::SpringSettings s;
  s.samples = 5'000;
  s.seed = 5;
  s.threads = 2;
  s.keep = 2'000;
  s.set_position = core::Vec3(0.2, 0.1, -0.1);
  return s;
}

TEST(SpringsViewModel, FitEqualsCoreAndTheWrittenDescriptionLoadsWithTheSprings) {
  test::qtApp();
  SpringsViewModel vm;
  vm.settings() = smallSprings();
  EXPECT_NEAR(vm.setPositionDegrees(0), 0.2 * 180.0 / core::kPi, 1e-9);
  QSignalSpy finished(&vm.runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(vm.run(model()));
  EXPECT_FALSE(waitFinished(vm.runner(), finished));
  const core::SpringResult direct = core::runSprings(model(), smallSprings());
  const auto rows = vm.jointRows();
  ASSERT_EQ(rows.size(), 3U);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(rows[std::size_t(i)].stiffness, direct.stiffness[i]);
    EXPECT_DOUBLE_EQ(rows[std::size_t(i)].rms_with, direct.rms_with[i]);
    EXPECT_DOUBLE_EQ(rows[std::size_t(i)].max_without, direct.max_without[i]);
    EXPECT_NEAR(rows[std::size_t(i)].rest_angle_deg, direct.rest_angle[i] * 180.0 / core::kPi,
                1e-9);
  }
  const HistogramPlot h = vm.residualHistogram(0);
  ASSERT_EQ(h.series.size(), 2U);
  EXPECT_EQ(h.x_title, QStringLiteral("|torque| [N\u00b7m]"));

  QTemporaryDir dir;
  const QString path = dir.filePath(QStringLiteral("sprung.json"));
  ASSERT_EQ(vm.writeSprungDescription(model(), path), QString());
  const core::DeviceModel loaded = core::loadDeviceModel(path.toStdString());
  EXPECT_TRUE(loaded.springs.enabled);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(loaded.springs.stiffness[i], direct.stiffness[int(i)],
                1e-9 * std::abs(direct.stiffness[int(i)]));
    EXPECT_NEAR(loaded.springs.rest_angle[i], direct.rest_angle[int(i)], 1e-9);
  }
  EXPECT_EQ(loaded.delta.forearm, model().delta.forearm);
  // The shipped reference is never overwritten.
  const QString reference = QString::fromStdString(core::referenceDevicePath());
  EXPECT_TRUE(SpringsViewModel::isShippedReference(reference));
  EXPECT_FALSE(vm.writeSprungDescription(model(), reference).isEmpty());
  // The default name is next to the source, never the source itself.
  const QString suggested = SpringsViewModel::defaultSprungPath(model(), dir.path());
  EXPECT_TRUE(suggested.endsWith(QStringLiteral("-springs.json"))) << suggested.toStdString();
  EXPECT_FALSE(SpringsViewModel::isShippedReference(suggested));

  const QString csv = dir.filePath(QStringLiteral("s.csv"));
  ASSERT_EQ(vm.exportCsv(csv), QString());
  QString header;
  EXPECT_EQ(countLines(csv, &header), int(direct.kept.size()) + 1);
  EXPECT_EQ(header, QString::fromLatin1(SpringsViewModel::kCsvHeader));
}

TEST(SpringsPanel, WriteAndReloadPutsTheSpringsIntoTheSession) {
  test::qtApp();
  DeviceSession session(model());
  SpringsPanel panel(session);
  for (int j = 0; j < 3; ++j)
    panel.setPositionBox(j)->setValue(10.0);
  QSignalSpy finished(&panel.viewModel().runner(), &AnalysisRunner::finished);
  ASSERT_TRUE(panel.startRun());
  waitFinished(panel.viewModel().runner(), finished);
  EXPECT_TRUE(panel.writeButton()->isEnabled());
  EXPECT_EQ(panel.table()->item(0, 0)->text(),
            QString::number(panel.viewModel().result()->stiffness[0], 'f', 4));
  QTemporaryDir dir;
  QSignalSpy changed(&session, &DeviceSession::modelChanged);
  const QString path = dir.filePath(QStringLiteral("with-springs.json"));
  ASSERT_EQ(panel.writeAndReload(path), QString());
  EXPECT_EQ(changed.count(), 1);
  EXPECT_TRUE(session.model().springs.enabled);
  EXPECT_NEAR(session.model().springs.stiffness[0], panel.viewModel().result()->stiffness[0], 1e-9);
  EXPECT_EQ(session.model().source, path.toStdString());

  // Its dialogs (the file dialog, then "Not written" for a folder that does not exist): F12
  // inside each triggers the e-stop, and each has the red button (docs/console.md).
  QAction estop;
  QSignalSpy stops(&estop, &QAction::triggered);
  EmergencyStopGuard stop_guard(estop, nullptr);
  int buttons = 0;
  test::ModalProbe probe([&](QWidget& dialog, int visits) {
    if (visits > 0) return;
    buttons +=
        dialog.findChild<QToolButton*>(QStringLiteral("dialogEmergencyStopButton")) != nullptr;
    QTest::keyClick(dialog.focusWidget() ? dialog.focusWidget() : &dialog, Qt::Key_F12);
    if (auto* files = qobject_cast<QFileDialog*>(&dialog))
      files->selectFile(dir.filePath(QStringLiteral("no-such-folder/x.json")));
    QMetaObject::invokeMethod(&dialog, "accept", Qt::QueuedConnection);
  });
  panel.writeButton()->click();
  EXPECT_EQ(probe.seen(), (QStringList{QStringLiteral("Write springs into device description"),
                                       QStringLiteral("Not written")}));
  EXPECT_EQ(stops.count(), 2);
  EXPECT_EQ(buttons, 2);
}

// `hapticon --tab ID --screenshot FILE` waits for the tab's quick first run and writes a PNG.
TEST(AnalysisTabs, EachTabsScreenshotIsANonEmptyPng) {
  QApplication& app = test::qtApp();
  QTemporaryDir dir;
  for (const char* tab : {"workspace", "accuracy", "springs"}) {
    const QString shot = dir.filePath(QStringLiteral("%1.png").arg(QLatin1String(tab)));
    const int status =
        runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--tab"),
                                    QString::fromLatin1(tab), QStringLiteral("--screenshot"), shot,
                                    QStringLiteral("--size"), QStringLiteral("1280x800"),
                                    QStringLiteral("--after-ms"), QStringLiteral("10")});
    EXPECT_EQ(status, 0) << tab;
    QImage image;
    ASSERT_TRUE(image.load(shot, "PNG")) << tab;
    EXPECT_EQ(image.size(), QSize(1280, 800)) << tab;
    // Colour maps and histograms: many distinct colours, not a blank window.
    QSet<QRgb> colours;
    for (int y = 0; y < image.height(); y += 5) {
      for (int x = 0; x < image.width(); x += 5)
        colours.insert(image.pixel(x, y));
    }
    EXPECT_GT(colours.size(), 60) << tab;
  }
}

TEST(AnalysisPlots, ColourRampAndTickSteps) {
  EXPECT_EQ(niceStep(100.0, 5), 20.0);
  EXPECT_EQ(niceStep(0.7, 6), 0.1);
  EXPECT_EQ(niceStep(3.0, 6), 0.5);
  EXPECT_NE(colourRamp(0.0), colourRamp(1.0));
  EXPECT_EQ(colourRamp(-1.0), colourRamp(0.0));
  EXPECT_EQ(colourRamp(2.0), colourRamp(1.0));
}

}  // namespace
}  // namespace hapticon::ui
