// SPDX-License-Identifier: MIT
// Live plots (model and Qt Charts panel) fed from the telemetry history, and the console's
// --connect sim screenshot and --stats-after-ms paths.
#include <gtest/gtest.h>

#include <QImage>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLineSeries>
#include <QTemporaryDir>
#include <QValueAxis>
#include <cmath>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/shell/console.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/plots/history_plot_feed.hpp"
#include "hapticon/ui/plots/live_plots_model.hpp"
#include "hapticon/ui/plots/live_plots_panel.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

// A synthetic history: q1 = sin(2 pi 1.3 t) with spikes, 1 kHz, n samples.
TelemetryHistory syntheticHistory(std::size_t n, double rate) {
  TelemetryHistory h(n);
  core::TelemetrySample s;
  for (std::size_t i = 0; i < n; ++i) {
    s.t = double(i) / rate;
    s.q_meas.setZero();
    s.q_meas(0) = std::sin(2.0 * core::kPi * 1.3 * s.t) + (i % 997 == 0 ? 0.5 : 0.0);
    s.has_truth = true;
    s.true_q = 0.9 * s.q_meas;
    s.tau(2) = 0.01 * double(i % 50);
    s.handle_valid = true;
    s.handle_position = core::Vec3(0.01, 0.02, 0.2 + 0.001 * std::cos(s.t));
    h.append(s);
  }
  return h;
}

TEST(LivePlotsModelTest, PointsRespectTheWindowAndMatchTheRawEnvelope) {
  for (double rate : {1000.0, 4000.0}) {
    const TelemetryHistory h = syntheticHistory(std::size_t(12 * rate), rate);
    LivePlotsModel m;
    m.setWindow(5.0);
    m.setColumns(LivePlotsModel::Positions, 600);
    ASSERT_TRUE(m.update(h));
    const double t1 = h.newestTime();
    EXPECT_DOUBLE_EQ(m.windowEnd(), t1);
    EXPECT_DOUBLE_EQ(m.windowStart(), t1 - 5.0);
    ASSERT_EQ(m.series(LivePlotsModel::Positions).size(), 14u);  // 7 measured + 7 true
    ASSERT_EQ(m.series(LivePlotsModel::Handle).size(), 3u);
    ASSERT_EQ(m.series(LivePlotsModel::Torques).size(), 7u);
    const double width = 5.0 / 600;
    const auto& meas = m.series(LivePlotsModel::Positions)[0];
    EXPECT_LE(meas.points.size(), 2u * 601u) << rate;
    EXPECT_GE(meas.points.size(), 600u) << rate;
    double lo = 1e9, hi = -1e9;
    for (const auto& p : meas.points) {
      EXPECT_GE(p.t, t1 - 5.0 - width);
      EXPECT_LE(p.t, t1);
      lo = std::min(lo, p.v);
      hi = std::max(hi, p.v);
    }
    // Brute force over the raw samples of the same columns, in degrees.
    double rlo = 1e9, rhi = -1e9;
    const double first_col = std::floor((t1 - 5.0) / width) * width;
    const auto [a, b] = h.range(first_col, t1);
    h.forEach({Quantity::MeasuredQ, 0}, a, b, [&](double, float v) {
      rlo = std::min(rlo, core::radToDeg(double(v)));
      rhi = std::max(rhi, core::radToDeg(double(v)));
    });
    EXPECT_NEAR(lo, rlo, 1e-9);
    EXPECT_NEAR(hi, rhi, 1e-9);
    // Handle in mm.
    double hlo = 0, hhi = 0;
    ASSERT_TRUE(m.valueRange(LivePlotsModel::Handle, hlo, hhi));
    // x = 10 mm is the smallest coordinate; z = 200 + cos(t) mm peaks inside the window at
    // the largest cos(t) over its samples.
    double zmax = -1e9;
    h.forEach({Quantity::HandlePosition, 2}, a, b,
              [&](double t, float) { zmax = std::max(zmax, 200.0 + std::cos(t)); });
    EXPECT_NEAR(hlo, 10.0, 1e-3);
    EXPECT_NEAR(hhi, zmax, 1e-3);
  }
}

TEST(LivePlotsModelTest, IncrementalUpdatesEqualARebuildAndPauseFreezes) {
  const double rate = 1000.0;
  const TelemetryHistory full = syntheticHistory(9000, rate);
  TelemetryHistory growing(9000);
  LivePlotsModel inc;
  inc.setWindow(2.0);
  inc.setJoint(0);
  ASSERT_EQ(inc.series(LivePlotsModel::Positions).size(), 2u);
  ASSERT_EQ(inc.series(LivePlotsModel::Torques).size(), 1u);
  core::TelemetrySample s;
  // Feed the same samples in chunks of 33 (a 30 Hz timer at 1 kHz).
  for (std::uint64_t i = 0; i < full.endSequence(); ++i) {
    s.t = full.time(i);
    s.q_meas.setZero();
    s.q_meas(0) = full.value({Quantity::MeasuredQ, 0}, i);
    s.has_truth = true;
    s.true_q.setZero();
    s.true_q(0) = full.value({Quantity::TrueQ, 0}, i);
    s.tau.setZero();
    s.handle_valid = true;
    s.handle_position = core::Vec3::Zero();
    growing.append(s);
    if (i % 33 == 0) inc.update(growing);
  }
  inc.update(growing);
  const std::uint64_t rebuilds = inc.rebuilds();
  EXPECT_EQ(rebuilds, 1u);  // only the first update rebuilt
  LivePlotsModel fresh;
  fresh.setWindow(2.0);
  fresh.setJoint(0);
  fresh.update(growing);
  const auto& a = inc.series(LivePlotsModel::Positions)[0].points;
  const auto& b = fresh.series(LivePlotsModel::Positions)[0].points;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].v, b[i].v);
  }
  inc.setPaused(true);
  growing.append(s);
  EXPECT_FALSE(inc.update(growing));
  inc.setPaused(false);
  EXPECT_TRUE(inc.update(growing));
}

// q1 = sin(2 pi t) [rad] at 1 kHz over `seconds`, plus `burst(t)` (a transient) where it is not 0.
template <typename Burst>
TelemetryHistory burstHistory(double seconds, Burst burst) {
  const std::size_t n = std::size_t(seconds * 1000.0);
  TelemetryHistory h(n);
  core::TelemetrySample s;
  for (std::size_t i = 0; i < n; ++i) {
    s.t = double(i) / 1000.0;
    s.q_meas.setZero();
    s.q_meas(0) = std::sin(2.0 * core::kPi * s.t) + burst(s.t);
    h.append(s);
  }
  return h;
}

// The range of sin(2 pi t) over the samples of the window [t1 - w, t1], computed directly.
void sineRange(const TelemetryHistory& h, double w, double& lo, double& hi) {
  lo = 1e9;
  hi = -1e9;
  const auto [a, b] = h.range(h.newestTime() - w, h.newestTime());
  for (std::uint64_t i = a; i < b; ++i) {
    const double v = std::sin(2.0 * core::kPi * h.time(i));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
}

HistoryPlotFeed sineFeed(double window) {
  HistoryPlotFeed feed(1);
  feed.setWindow(window);
  feed.setColumns(0, 600);
  PlotSeries q;
  q.label = "q1";
  q.signal = {Quantity::MeasuredQ, 0, -1};
  feed.setSeries(0, {q});
  return feed;
}

TEST(HistoryPlotFeedTest, RobustRangeLeavesOutAStartUpTransientButKeepsTheMotion) {
  // A filter's start-up: +-20 (20 times the motion) alternating over the first 40 ms.
  const TelemetryHistory h = burstHistory(4.0, [](double t) {
    return t < 0.04 ? (int(t * 1000.0) % 2 == 0 ? 20.0 : -20.0) : 0.0;
  });
  HistoryPlotFeed feed = sineFeed(5.0);  // the window still holds the start
  ASSERT_TRUE(feed.update(h));
  double lo = 0, hi = 0;
  ASSERT_TRUE(feed.valueRange(0, lo, hi));
  EXPECT_GT(hi, 19.0);  // the plain range is the transient's
  EXPECT_LT(lo, -19.0);
  double slo = 0, shi = 0;
  sineRange(h, 5.0, slo, shi);
  ASSERT_TRUE(feed.robustRange(0, lo, hi));
  EXPECT_NEAR(lo, slo, 1e-6);
  EXPECT_NEAR(hi, shi, 1e-6);
}

TEST(HistoryPlotFeedTest, RobustRangeLeavesOutARestartInsideTheWindow) {
  // A restart at t = 6 s: a 30 ms transient of +-15, 5 s window ending at 8 s.
  const TelemetryHistory h = burstHistory(8.0, [](double t) {
    return t >= 6.0 && t < 6.03 ? (int(t * 1000.0) % 2 == 0 ? 15.0 : -15.0) : 0.0;
  });
  HistoryPlotFeed feed = sineFeed(5.0);
  ASSERT_TRUE(feed.update(h));
  double lo = 0, hi = 0, slo = 0, shi = 0;
  sineRange(h, 5.0, slo, shi);
  ASSERT_TRUE(feed.robustRange(0, lo, hi));
  EXPECT_NEAR(lo, slo, 1e-6);
  EXPECT_NEAR(hi, shi, 1e-6);
}

TEST(HistoryPlotFeedTest, RobustRangeEqualsTheFullRangeWithoutOutliers) {
  // Plain motion, and motion with a lasting step (+3 from 5 s on): nothing is left out.
  for (const double step_at : {1e9, 5.0}) {
    const TelemetryHistory h =
        burstHistory(8.0, [step_at](double t) { return t >= step_at ? 3.0 : 0.0; });
    HistoryPlotFeed feed = sineFeed(5.0);
    ASSERT_TRUE(feed.update(h));
    double lo = 0, hi = 0, rlo = 0, rhi = 0;
    ASSERT_TRUE(feed.valueRange(0, lo, hi));
    ASSERT_TRUE(feed.robustRange(0, rlo, rhi));
    EXPECT_EQ(rlo, lo) << step_at;
    EXPECT_EQ(rhi, hi) << step_at;
  }
  HistoryPlotFeed empty = sineFeed(5.0);
  double lo = 0, hi = 0;
  EXPECT_FALSE(empty.robustRange(0, lo, hi));
}

TEST(LivePlotsPanelTest, ChartsFillFromTheControllerAndFollowTheWindow) {
  test::qtApp();
  DeviceSession session{core::DeviceModel{}};
  EngineController c(session);
  LivePlotsPanel panel(c);
  panel.resize(1000, 800);
  panel.show();
  ConnectionSettings s;
  s.config.rate_hz = 1000.0;
  s.config.options["scenario"] = "operator";
  s.config.options["scenario_controller"] = "1";
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  ASSERT_EQ(c.connectDevice(s).toStdString(), "");
  // 3.5 s of device time in chunks the telemetry ring holds (2048); each drain's
  // telemetryUpdated redraws the visible panel.
  for (int i = 0; i < 7; ++i)
    c.runCycles(500);
  EXPECT_EQ(c.status().telemetry_dropped, 0u);
  EXPECT_GE(panel.frames(), 1u);
  panel.setWindow(2.0);
  const double t1 = c.history().newestTime();
  EXPECT_NEAR(t1, 3.499, 1e-9);
  for (int p = 0; p < LivePlotsModel::kPlotCount; ++p) {
    EXPECT_DOUBLE_EQ(panel.xAxis(p)->min(), t1 - 2.0);
    EXPECT_DOUBLE_EQ(panel.xAxis(p)->max(), t1);
    const auto& qs = panel.chartSeries(p);
    const auto& ms = panel.model().series(p);
    ASSERT_EQ(qs.size(), ms.size());
    const int cols = panel.model().columns(p);
    for (std::size_t i = 0; i < qs.size(); ++i) {
      EXPECT_EQ(qs[i]->count(), qsizetype(ms[i].points.size()));
      EXPECT_GT(qs[i]->count(), cols / 2) << "plot " << p << " series " << i;
      EXPECT_LE(qs[i]->count(), 2 * (cols + 1));
      for (const QPointF& pt : qs[i]->points()) {
        ASSERT_GE(pt.x(), t1 - 2.0 - 2.0 / cols);
        ASSERT_LE(pt.x(), t1);
      }
    }
    // Autoscale: the y range holds every point.
    double lo = 0, hi = 0;
    ASSERT_TRUE(panel.model().valueRange(p, lo, hi));
    EXPECT_LE(panel.yAxis(p)->min(), lo);
    EXPECT_GE(panel.yAxis(p)->max(), hi);
  }
  EXPECT_EQ(panel.yAxis(LivePlotsModel::Positions)->titleText(),
            QStringLiteral("[\u00b0]"));
  EXPECT_EQ(panel.yAxis(LivePlotsModel::Handle)->titleText(),
            QStringLiteral("[mm]"));
  // One joint: measured and true of that joint only; pause freezes the points.
  panel.setJoint(2);
  EXPECT_EQ(panel.chartSeries(LivePlotsModel::Positions).size(), 2u);
  panel.setPaused(true);
  const qsizetype before = panel.chartSeries(LivePlotsModel::Torques)[0]->count();
  const QPointF last_before = panel.chartSeries(LivePlotsModel::Torques)[0]->points().last();
  c.runCycles(500);
  EXPECT_EQ(panel.chartSeries(LivePlotsModel::Torques)[0]->count(), before);
  EXPECT_EQ(panel.chartSeries(LivePlotsModel::Torques)[0]->points().last(), last_before);
  panel.setPaused(false);
  EXPECT_NEAR(panel.xAxis(0)->max(), 3.999, 1e-9);
}

TEST(ConsoleConnect, ScreenshotWithConnectSimWritesAPng) {
  QApplication& app = test::qtApp();
  QTemporaryDir dir;
  const QString shot = dir.filePath(QStringLiteral("live.png"));
  const int status = runConsole(
      app, {QStringLiteral("hapticon"), QStringLiteral("--connect"), QStringLiteral("sim"),
            QStringLiteral("--screenshot"), shot, QStringLiteral("--after-ms"),
            QStringLiteral("700"), QStringLiteral("--size"), QStringLiteral("1280x860")});
  EXPECT_EQ(status, 0);
  QImage image;
  ASSERT_TRUE(image.load(shot, "PNG"));
  EXPECT_EQ(image.size(), QSize(1280, 860));
  int differing = 0;
  const QRgb corner = image.pixel(0, 0);
  for (int y = 0; y < image.height(); y += 5) {
    for (int x = 0; x < image.width(); x += 5)
      differing += image.pixel(x, y) != corner;
  }
  EXPECT_GT(differing, 2000);
}

TEST(ConsoleConnect, StatsAfterMsPrintsTheCountersAsJson) {
  QApplication& app = test::qtApp();
  testing::internal::CaptureStdout();
  const int status = runConsole(
      app, {QStringLiteral("hapticon"), QStringLiteral("--connect"), QStringLiteral("sim"),
            QStringLiteral("--stats-after-ms"), QStringLiteral("600"), QStringLiteral("--size"),
            QStringLiteral("1000x700")});
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(status, 0);
  const QJsonDocument doc = QJsonDocument::fromJson(QByteArray::fromStdString(out));
  ASSERT_TRUE(doc.isObject()) << out;
  const QJsonObject o = doc.object();
  EXPECT_EQ(o.value(QStringLiteral("current_panel")).toString(), QStringLiteral("plots"));
  EXPECT_GT(o.value(QStringLiteral("duration_s")).toDouble(), 0.5);
  EXPECT_GT(o.value(QStringLiteral("ui_thread_cpu_s")).toDouble(), 0.0);
  EXPECT_GE(o.value(QStringLiteral("plot_frames")).toDouble(), 1.0);
  const QJsonObject e = o.value(QStringLiteral("engine")).toObject();
  EXPECT_GT(e.value(QStringLiteral("cycles")).toDouble(), 100.0) << out;
  EXPECT_EQ(e.value(QStringLiteral("rate_hz")).toDouble(), 1000.0);
  EXPECT_TRUE(e.contains(QStringLiteral("missed_deadlines")));
  EXPECT_TRUE(parseConsoleOptions(
                  {QStringLiteral("hapticon"), QStringLiteral("--rate"), QStringLiteral("3000")})
                  .message.contains(QStringLiteral("--rate")));
  EXPECT_TRUE(parseConsoleOptions({QStringLiteral("hapticon"), QStringLiteral("--scenario"),
                                   QStringLiteral("moon")})
                  .message.contains(QStringLiteral("moon")));
}

}  // namespace
}  // namespace hapticon::ui
