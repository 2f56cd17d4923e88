// SPDX-License-Identifier: MIT
// HistoryPlotFeed's robust range, and the console's --connect sim screenshot and
// --stats-after-ms paths (the Live plots tab itself: test_live_plots.cpp).
#include <gtest/gtest.h>

#include <QImage>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLineSeries>
#include <QTemporaryDir>
#include <QValueAxis>
#include <cmath>

#include "hapticon/core/estimation/estimator.hpp"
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
  EXPECT_EQ(o.value(QStringLiteral("plot_view")).toString(), QStringLiteral("Joint estimates"));
  EXPECT_TRUE(o.contains(QStringLiteral("plot_painted_frames")));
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
  EXPECT_EQ(parseConsoleOptions({QStringLiteral("hapticon"), QStringLiteral("--connect"),
                                 QStringLiteral("sim"), QStringLiteral("--compare"),
                                 QStringLiteral("nope")})
                .message,
            QStringLiteral("--compare: unknown estimator 'nope' (known: ") +
                [] {
                  QStringList n;
                  for (const std::string& name : core::estimatorNames())
                    n << QString::fromStdString(name);
                  return n.join(QStringLiteral(", "));
                }() +
                QStringLiteral(")"));
  EXPECT_EQ(parseConsoleOptions({QStringLiteral("hapticon"), QStringLiteral("--stats-from-ms"),
                                 QStringLiteral("500")})
                .message,
            QStringLiteral("--stats-from-ms: needs --stats-after-ms larger than it"));
}

}  // namespace
}  // namespace hapticon::ui
