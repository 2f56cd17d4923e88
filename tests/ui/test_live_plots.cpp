// SPDX-License-Identifier: MIT
// The Live plots tab: the handle's twist and acceleration in the telemetry history, the
// estimates, handle and measured views of LivePlotsModel (series, units, legends, the comparison
// estimator, min/max decimation checked against a direct computation over the raw samples) and
// the panel fed by a stepped simulator.
#include <gtest/gtest.h>

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QLegend>
#include <QLegendMarker>
#include <QLineSeries>
#include <QValueAxis>
#include <cmath>
#include <map>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"
#include "hapticon/ui/plots/live_plots_model.hpp"
#include "hapticon/ui/plots/live_plots_panel.hpp"
#include "hapticon/ui/plots/plot_trace_item.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

TEST(LivePlotsHistory, KeepsTheHandleTwistAndAccelerationInTheBaseFrame) {
  TelemetryHistory h(10);
  core::TelemetrySample s;
  s.handle_valid = true;
  for (int i = 0; i < 6; ++i) {
    s.handle_twist(i) = 0.1 * (i + 1);
    s.handle_accel(i) = -1.0 * (i + 1);
  }
  h.append(s);
  s.handle_valid = false;  // no pose: nothing to show
  h.append(s);
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(h.value({Quantity::HandleTwist, i}, 0), float(0.1 * (i + 1))) << i;
    EXPECT_FLOAT_EQ(h.value({Quantity::HandleAccel, i}, 0), float(-1.0 * (i + 1))) << i;
    EXPECT_TRUE(std::isnan(h.value({Quantity::HandleTwist, i}, 1))) << i;
    EXPECT_TRUE(std::isnan(h.value({Quantity::HandleAccel, i}, 1))) << i;
  }
  EXPECT_EQ(componentCount(Quantity::HandleTwist), 6);
  EXPECT_FALSE(perEstimator(Quantity::HandleAccel));
  EXPECT_FALSE(h.has({Quantity::HandleTwist, 6}));
  EXPECT_EQ(signalName({Quantity::HandleTwist, 1}), "handle_vy");
  EXPECT_EQ(signalName({Quantity::HandleTwist, 5}), "handle_wz");
  EXPECT_EQ(signalName({Quantity::HandleAccel, 0}), "handle_ax");
  EXPECT_EQ(signalName({Quantity::HandleAccel, 4}), "handle_alphay");
  // The other quantities keep their places.
  s.handle_valid = true;
  s.handle_position = core::Vec3(1.0, 2.0, 3.0);
  s.has_truth = true;
  s.true_tau_ext = core::Vec6::Constant(7.0);
  h.append(s);
  EXPECT_FLOAT_EQ(h.value({Quantity::HandlePosition, 2}, 2), 3.0f);
  EXPECT_FLOAT_EQ(h.value({Quantity::TrueTauExt, 5}, 2), 7.0f);
}

using View = LivePlotsModel::View;
constexpr double kDeg = 180.0 / core::kPi;

// Synthetic telemetry at `rate` Hz over `seconds`: joint j's primary estimate
// q̂ = 0.1 (j + 1) sin(2 pi 0.7 t) [rad] plus a spike every 997 samples, q̂̇ and q̂̈ scaled
// copies, the truth 0.9 q̂, comparison slot 2 at -q̂, and a handle moving on known lines.
TelemetryHistory syntheticHistory(double seconds, double rate) {
  const auto n = std::size_t(seconds * rate);
  TelemetryHistory h(n);
  core::TelemetrySample s;
  for (std::size_t i = 0; i < n; ++i) {
    s.t = double(i) / rate;
    const double base = std::sin(2.0 * core::kPi * 0.7 * s.t) + (i % 997 == 0 ? 0.5 : 0.0);
    s.primary.active = s.primary.valid = true;
    for (int j = 0; j < 7; ++j) {
      s.primary.q(j) = 0.1 * (j + 1) * base;
      s.primary.qd(j) = 2.0 * s.primary.q(j);
      s.primary.qdd(j) = -5.0 * s.primary.q(j);
    }
    s.comparison[2].active = s.comparison[2].valid = true;
    s.comparison[2].q = -s.primary.q;
    s.comparison[2].qd = -s.primary.qd;
    s.comparison[2].qdd = -s.primary.qdd;
    s.has_truth = true;
    s.true_q = 0.9 * s.primary.q;
    s.true_qd = 0.9 * s.primary.qd;
    s.true_qdd = 0.9 * s.primary.qdd;
    s.q_meas = s.primary.q;
    s.tau = core::Vec7::Constant(0.01 * base);
    s.handle_valid = true;
    s.handle_position = core::Vec3(0.01, 0.02, 0.2 + 0.001 * base);
    for (int c = 0; c < 6; ++c) {
      s.handle_twist(c) = 0.01 * (c + 1) * base;
      s.handle_accel(c) = 0.5 * (c + 1) * base;
    }
    h.append(s);
  }
  return h;
}

TEST(LivePlotsModelTest, EveryJointShowsItsEstimatesOverTheTruthWithTheComparison) {
  LivePlotsModel m;
  EXPECT_EQ(m.view(), View::Estimates);
  m.setTruth(true);
  m.setPrimaryName("nmkf");
  m.setComparison(2, "ekf");
  const std::array<Quantity, 3> est{Quantity::EstimateQ, Quantity::EstimateQd,
                                    Quantity::EstimateQdd};
  const std::array<Quantity, 3> truth{Quantity::TrueQ, Quantity::TrueQd, Quantity::TrueQdd};
  const std::array<std::string, 3> row_title{" angle", " rate", " acceleration"};
  const std::array<std::string, 3> unit{"[\u00b0]", "[\u00b0/s]", "[\u00b0/s\u00b2]"};
  ASSERT_EQ(LivePlotsModel::plotCount(View::Estimates), 21);
  EXPECT_EQ(m.shownPlots().size(), 21u);
  for (int row = 0; row < 3; ++row) {
    for (int j = 0; j < 7; ++j) {
      const int p = LivePlotsModel::estimatePlot(row, j);
      const std::string J = "J" + std::to_string(j + 1);
      EXPECT_EQ(LivePlotsModel::title(View::Estimates, p),
                J + (j == 6 ? " gripper" : "") + row_title[std::size_t(row)]);
      EXPECT_EQ(LivePlotsModel::yTitle(View::Estimates, p), unit[std::size_t(row)]);
      const auto& s = m.series(p);
      ASSERT_EQ(s.size(), 3u) << p;
      // The truth first, the primary last (drawn on top). The grid's titles name the joint.
      EXPECT_EQ(s[0].label, "truth");
      EXPECT_TRUE(s[0].truth);
      EXPECT_EQ(s[0].signal, (SignalId{truth[std::size_t(row)], j, -1}));
      EXPECT_EQ(s[1].label, "ekf");
      EXPECT_FALSE(s[1].truth);
      EXPECT_EQ(s[1].signal, (SignalId{est[std::size_t(row)], j, 2}));
      EXPECT_EQ(s[2].label, "nmkf");
      EXPECT_EQ(s[2].signal, (SignalId{est[std::size_t(row)], j, -1}));
      for (const auto& x : s)
        EXPECT_DOUBLE_EQ(x.scale, kDeg);
    }
  }
  // One joint: its three plots only, the legends naming it.
  m.setJoint(2);
  ASSERT_EQ(m.series(LivePlotsModel::estimatePlot(0, 2)).size(), 3u);
  EXPECT_EQ(m.series(LivePlotsModel::estimatePlot(0, 2))[0].label, "J3 truth");
  EXPECT_EQ(m.series(LivePlotsModel::estimatePlot(0, 2))[1].label, "J3 ekf");
  EXPECT_EQ(m.series(LivePlotsModel::estimatePlot(0, 2))[2].label, "J3 nmkf");
  // No comparison, no truth (a real device).
  m.setComparison(-1, "ekf");
  m.setTruth(false);
  EXPECT_EQ(m.shownPlots(), (std::vector<int>{2, 9, 16}));
  EXPECT_TRUE(m.series(LivePlotsModel::estimatePlot(0, 0)).empty());
  ASSERT_EQ(m.series(LivePlotsModel::estimatePlot(1, 2)).size(), 1u);
  EXPECT_EQ(m.series(LivePlotsModel::estimatePlot(1, 2))[0].label, "J3 nmkf");
  EXPECT_EQ(m.comparisonName(), "");
}

TEST(LivePlotsModelTest, HandleAndMeasuredViewsNameTheirSeriesInOperatorUnits) {
  LivePlotsModel m;
  m.setView(View::Handle);
  EXPECT_EQ(m.shownPlots(), (std::vector<int>{0, 1, 2, 3}));
  const std::array<std::array<std::string, 3>, 4> labels{
      {{"x", "y", "z"}, {"vx", "vy", "vz"}, {"ax", "ay", "az"}, {"\u03c9x", "\u03c9y", "\u03c9z"}}};
  const std::array<std::string, 4> units{"[mm]", "[mm/s]", "[m/s\u00b2]", "[\u00b0/s]"};
  for (int p = 0; p < 4; ++p) {
    EXPECT_EQ(LivePlotsModel::yTitle(View::Handle, p), units[std::size_t(p)]);
    EXPECT_NE(LivePlotsModel::title(View::Handle, p).find("(base frame)"), std::string::npos);
    ASSERT_EQ(m.series(p).size(), 3u);
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(m.series(p)[std::size_t(c)].label, labels[std::size_t(p)][std::size_t(c)]);
  }
  // The values in those units, against the synthetic motion's own extremes.
  const TelemetryHistory h = syntheticHistory(6.0, 1000.0);
  m.setWindow(5.0);
  ASSERT_TRUE(m.update(h));
  double blo = 1e9, bhi = -1e9;  // the motion's `base` over the window's samples
  const auto [a, b] = h.range(h.newestTime() - 5.0 - 5.0 / 800, h.newestTime());
  h.forEach({Quantity::MeasuredQ, 0}, a, b, [&](double, float v) {
    blo = std::min(blo, double(v) / 0.1);
    bhi = std::max(bhi, double(v) / 0.1);
  });
  double lo = 0, hi = 0;
  ASSERT_TRUE(m.valueRange(LivePlotsModel::HandleVelocity, lo, hi));
  EXPECT_NEAR(lo, 1000.0 * 0.03 * blo, 1e-3);  // vz = 0.03 base [m/s] -> mm/s
  EXPECT_NEAR(hi, 1000.0 * 0.03 * bhi, 1e-3);
  ASSERT_TRUE(m.valueRange(LivePlotsModel::HandleAcceleration, lo, hi));
  EXPECT_NEAR(lo, 1.5 * blo, 1e-4);  // az = 1.5 base [m/s²]
  EXPECT_NEAR(hi, 1.5 * bhi, 1e-4);
  ASSERT_TRUE(m.valueRange(LivePlotsModel::HandleAngularVelocity, lo, hi));
  EXPECT_NEAR(lo, kDeg * 0.06 * blo, 1e-3);  // omega_z = 0.06 base [rad/s] -> °/s
  EXPECT_NEAR(hi, kDeg * 0.06 * bhi, 1e-3);

  m.setView(View::Measured);
  m.setTruth(true);
  ASSERT_EQ(m.series(LivePlotsModel::MeasuredAngles).size(), 7u);  // all joints: no truth
  EXPECT_EQ(m.series(LivePlotsModel::MeasuredTorques)[3].label, "J4 \u03c4");
  EXPECT_EQ(LivePlotsModel::yTitle(View::Measured, LivePlotsModel::MeasuredTorques),
            std::string("[N\u00b7m]"));
  m.setJoint(3);
  ASSERT_EQ(m.series(LivePlotsModel::MeasuredAngles).size(), 2u);
  EXPECT_EQ(m.series(LivePlotsModel::MeasuredAngles)[0].label, "J4 truth");
  EXPECT_EQ(m.series(LivePlotsModel::MeasuredAngles)[1].label, "J4 measured");
}

TEST(LivePlotsModelTest, DecimationKeepsEveryColumnsMinimumAndMaximum) {
  for (const double rate : {1000.0, 4000.0}) {
    const TelemetryHistory h = syntheticHistory(8.0, rate);
    LivePlotsModel m;
    m.setTruth(true);
    m.setComparison(2, "ekf");
    m.setWindow(5.0);
    const int columns = 320;
    const int p = LivePlotsModel::estimatePlot(LivePlotsModel::Acceleration, 4);
    m.setColumns(View::Estimates, p, columns);
    ASSERT_TRUE(m.update(h));
    const double width = 5.0 / columns;
    const double t1 = h.newestTime();
    for (const auto& s : m.series(p)) {
      // Direct computation: every raw sample of the window's columns, by column, in degrees.
      std::map<std::int64_t, std::pair<double, double>> raw;
      const std::int64_t k0 = std::int64_t(std::floor((t1 - 5.0) / width));
      const auto [a, b] = h.range(double(k0) * width, t1);
      h.forEach(s.signal, a, b, [&](double t, float v) {
        const std::int64_t k = std::int64_t(std::floor(t / width));
        if (k < k0) return;
        const double d = kDeg * double(v);
        auto [it, fresh] = raw.try_emplace(k, d, d);
        if (!fresh) {
          it->second.first = std::min(it->second.first, d);
          it->second.second = std::max(it->second.second, d);
        }
      });
      std::map<std::int64_t, std::pair<double, double>> shown;
      std::map<std::int64_t, int> count;
      for (const core::DecimatedPoint& q : s.points) {
        const std::int64_t k = std::int64_t(std::floor(q.t / width));
        auto [it, fresh] = shown.try_emplace(k, q.v, q.v);
        it->second.first = std::min(it->second.first, q.v);
        it->second.second = std::max(it->second.second, q.v);
        ++count[k];
      }
      ASSERT_EQ(shown.size(), raw.size()) << s.label << " at " << rate << " Hz";
      for (const auto& [k, mm] : raw) {
        ASSERT_TRUE(shown.count(k)) << s.label << " column " << k;
        EXPECT_NEAR(shown[k].first, mm.first, 1e-9) << s.label << " column " << k;
        EXPECT_NEAR(shown[k].second, mm.second, 1e-9) << s.label << " column " << k;
        EXPECT_LE(count[k], 2) << s.label << " column " << k;
      }
      EXPECT_LE(s.points.size(), 2u * (columns + 1));
    }
  }
}

TEST(LivePlotsModelTest, OnlyTheCurrentViewIsFedAndPauseFreezesIt) {
  const TelemetryHistory h = syntheticHistory(3.0, 1000.0);
  LivePlotsModel m;
  ASSERT_TRUE(m.update(h));
  EXPECT_FALSE(m.series(View::Estimates, 0).front().points.empty());
  EXPECT_TRUE(m.series(View::Handle, 0).front().points.empty());
  m.setView(View::Handle);
  ASSERT_TRUE(m.update(h));
  EXPECT_FALSE(m.series(View::Handle, 0).front().points.empty());
  m.setPaused(true);
  EXPECT_FALSE(m.update(h));
}

ConnectionSettings steppedSim() {
  ConnectionSettings s;
  s.config.rate_hz = 1000.0;
  s.config.options["scenario"] = "operator";
  s.config.options["scenario_controller"] = "1";
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  return s;
}

QStringList legendNames(const QChart* chart) {
  QStringList names;
  if (!chart->legend()->isVisible()) return names;
  for (QLegendMarker* m : chart->legend()->markers())
    names << m->label();
  return names;
}

TEST(LivePlotsPanelTest, ShowsEveryJointsEstimatesOverTheTruthAndTheChosenComparison) {
  test::qtApp();
  test::QtWarningGuard warnings;
  DeviceSession session{core::referenceDevice()};
  EngineController c(session);
  {
    LivePlotsPanel panel(c);
    panel.resize(1270, 660);
    panel.show();
    ASSERT_EQ(c.connectDevice(steppedSim()).toStdString(), "");
    core::Engine* e = c.engine();
    ASSERT_TRUE(
        e->setComparisonEstimator(0, core::makeEstimator("ekf", e->model(), e->options().rate_hz))
            .posted());
    for (int i = 0; i < 6; ++i)
      c.runCycles(500);
    panel.refresh(true);
    EXPECT_EQ(c.status().telemetry_dropped, 0u);
    // The comparison box lists the running comparison; until the operator chooses, it is shown.
    QComboBox* box = panel.comparisonBox();
    ASSERT_EQ(box->count(), 2);
    EXPECT_EQ(box->itemText(0), QStringLiteral("none"));
    EXPECT_EQ(box->itemText(1), QStringLiteral("ekf"));
    EXPECT_EQ(panel.model().comparisonSlot(), 0);
    const std::string primary = e->estimatorTable().primary;
    const double t1 = panel.model().windowEnd();
    EXPECT_EQ(t1, c.history().newestTime());
    const std::array<QString, 3> units{QStringLiteral("[\u00b0]"), QStringLiteral("[\u00b0/s]"),
                                       QStringLiteral("[\u00b0/s\u00b2]")};
    for (int row = 0; row < 3; ++row) {
      for (int j = 0; j < 7; ++j) {
        const int p = LivePlotsModel::estimatePlot(row, j);
        const QString J = QStringLiteral("J%1").arg(j + 1);
        EXPECT_TRUE(panel.chartView(View::Estimates, p)->isVisible()) << p;
        EXPECT_EQ(panel.yAxis(View::Estimates, p)->titleText(), units[std::size_t(row)]);
        EXPECT_TRUE(panel.chart(View::Estimates, p)->title().startsWith(J));
        EXPECT_EQ(legendNames(panel.chart(View::Estimates, p)),
                  (QStringList{QStringLiteral("truth"), QStringLiteral("ekf"),
                               QString::fromStdString(primary)}));
        // Every line has its points, inside the plot area, the time axis ending now.
        EXPECT_DOUBLE_EQ(panel.xAxis(View::Estimates, p)->max(), 0.0);
        EXPECT_DOUBLE_EQ(panel.xAxis(View::Estimates, p)->min(), -panel.model().window());
        const PlotTraceItem* traces = panel.traces(View::Estimates, p);
        const auto& ms = panel.model().series(View::Estimates, p);
        ASSERT_EQ(traces->traces().size(), ms.size());
        EXPECT_TRUE(traces->traces()[0].wide);  // the truth, under the estimates
        const QRectF area = traces->area();
        for (std::size_t i = 0; i < ms.size(); ++i) {
          ASSERT_GT(ms[i].points.size(), 10u) << p << " " << i;
          ASSERT_EQ(traces->traces()[i].points.size(), qsizetype(ms[i].points.size()));
          // Each point at the centre of its pixel column, the newest column at the right edge.
          const int cols = panel.model().columns(View::Estimates, p);
          const double px = area.width() / cols;
          const double width = 30.0 / cols;
          for (qsizetype k = 0; k < traces->traces()[i].points.size(); ++k) {
            const double col =
                std::floor(t1 / width) - std::floor(ms[i].points[std::size_t(k)].t / width);
            ASSERT_NEAR(traces->traces()[i].points[k].x(), area.right() - (col + 0.5) * px, 1e-6);
            ASSERT_GE(traces->traces()[i].points[k].x(), area.left() - px);
          }
        }
        // Autoscale: the axis holds the lines' robust range.
        double lo = 0, hi = 0;
        ASSERT_TRUE(panel.model().robustRange(p, lo, hi));
        EXPECT_LE(panel.yAxis(View::Estimates, p)->min(), lo);
        EXPECT_GE(panel.yAxis(View::Estimates, p)->max(), hi);
      }
    }
    EXPECT_EQ(panel.xAxis(View::Estimates, 14)->titleText(), QStringLiteral("t \u2212 now [s]"));
    EXPECT_TRUE(panel.xAxis(View::Estimates, 0)->titleText().isEmpty());  // one per column
    // One joint, no comparison: three charts.
    panel.setJoint(4);
    panel.setComparisonSlot(-1);
    EXPECT_EQ(panel.model().comparisonSlot(), -1);
    for (int p = 0; p < 21; ++p)
      EXPECT_EQ(panel.chartView(View::Estimates, p)->isVisible(), p % 7 == 4) << p;
    EXPECT_EQ(legendNames(panel.chart(View::Estimates, 11)),
              (QStringList{QStringLiteral("J5 truth"),
                           QStringLiteral("J5 ") + QString::fromStdString(primary)}));
    // The handle view: its four charts, named series, points.
    panel.setView(View::Handle);
    c.runCycles(100);
    panel.refresh(true);
    for (int p = 0; p < 4; ++p) {
      EXPECT_TRUE(panel.chartView(View::Handle, p)->isVisible());
      EXPECT_EQ(panel.legendSeries(View::Handle, p).size(), 3u);
      for (const auto& t : panel.traces(View::Handle, p)->traces())
        EXPECT_GT(t.points.size(), 10);
    }
    EXPECT_EQ(legendNames(panel.chart(View::Handle, LivePlotsModel::HandleAngularVelocity)),
              (QStringList{QStringLiteral("\u03c9x"), QStringLiteral("\u03c9y"),
                           QStringLiteral("\u03c9z")}));
    EXPECT_EQ(panel.yAxis(View::Handle, LivePlotsModel::HandleAcceleration)->titleText(),
              QStringLiteral("[m/s\u00b2]"));
    // Pause freezes the lines.
    panel.setPaused(true);
    const QPolygonF before = panel.traces(View::Handle, 0)->traces()[0].points;
    c.runCycles(300);
    panel.refresh();
    EXPECT_EQ(panel.traces(View::Handle, 0)->traces()[0].points, before);
    panel.setPaused(false);
    panel.setView(View::Measured);
    EXPECT_EQ(legendNames(panel.chart(View::Measured, LivePlotsModel::MeasuredAngles)),
              (QStringList{QStringLiteral("J5 truth"), QStringLiteral("J5 measured")}));
    c.disconnectDevice();
  }
  EXPECT_TRUE(warnings.warnings().isEmpty())
      << warnings.warnings().join(QStringLiteral("\n")).toStdString();
}

}  // namespace
}  // namespace hapticon::ui
