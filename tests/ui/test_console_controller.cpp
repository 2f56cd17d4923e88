// SPDX-License-Identifier: MIT
// The console's engine controller, telemetry history and Device panel with the simulated
// backend. Transitions are checked in stepped mode (deterministic: telemetry counts, not
// timing); one test runs the real-time worker and waits on telemetry.
#include <gtest/gtest.h>

#include <QElapsedTimer>
#include <QLabel>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <cmath>
#include <fstream>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings simSettings(const std::string& scenario, EngineMode mode, double rate = 1000.0) {
  ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = rate;
  s.config.seed = 3;
  s.config.options["scenario"] = scenario;
  s.config.options["scenario_controller"] = "1";
  s.mode = mode;
  s.try_realtime = false;
  return s;
}

// Waits (running the event loop) until pred() holds; false on timeout.
template <typename Pred>
bool waitUntil(QObject* sender, Pred pred, int timeout_ms = 15000) {
  QSignalSpy spy(sender, SIGNAL(telemetryUpdated()));
  QElapsedTimer clock;
  clock.start();
  while (!pred()) {
    if (clock.elapsed() > timeout_ms) return false;
    spy.wait(100);
  }
  return true;
}

class ConsoleController : public ::testing::Test {
 protected:
  ConsoleController() : session_(core::DeviceModel{}) { test::qtApp(); }
  DeviceSession session_;
};

TEST(TelemetryHistoryTest, RingKeepsTheNewestSamplesAndAnswersTimeWindows) {
  TelemetryHistory h(100);
  EXPECT_TRUE(h.empty());
  core::TelemetrySample s;
  for (int i = 0; i < 250; ++i) {
    s.t = 0.01 * i;
    s.q_meas = core::Vec7::Constant(0.001 * i);
    s.has_truth = i % 2 == 0;
    s.true_q = core::Vec7::Constant(-0.001 * i);
    s.handle_valid = true;
    s.handle_position = core::Vec3(i, 2 * i, 3 * i);
    h.append(s);
  }
  EXPECT_EQ(h.size(), 100u);
  EXPECT_EQ(h.firstSequence(), 150u);
  EXPECT_EQ(h.endSequence(), 250u);
  EXPECT_DOUBLE_EQ(h.oldestTime(), 1.5);
  EXPECT_DOUBLE_EQ(h.newestTime(), 2.49);
  EXPECT_FLOAT_EQ(h.value({Quantity::MeasuredQ, 3}, 200), 0.2f);
  EXPECT_FLOAT_EQ(h.value({Quantity::HandlePosition, 2}, 249), 3.0f * 249);
  EXPECT_TRUE(std::isnan(h.value({Quantity::TrueQ, 0}, 201)));  // no truth in odd samples
  EXPECT_FLOAT_EQ(h.value({Quantity::TrueQ, 0}, 200), -0.2f);
  EXPECT_TRUE(std::isnan(h.value({Quantity::MeasuredQ, 0}, 10)));  // overwritten
  // [2.0, 2.2] holds samples 200..220.
  const auto [a, b] = h.range(2.0 - 1e-9, 2.2 + 1e-9);
  EXPECT_EQ(a, 200u);
  EXPECT_EQ(b, 221u);
  std::vector<double> t, v;
  h.copy({Quantity::MeasuredQ, 0}, 2.0 - 1e-9, 2.2 + 1e-9, t, v);
  ASSERT_EQ(t.size(), 21u);
  EXPECT_DOUBLE_EQ(t.front(), 2.0);
  EXPECT_NEAR(v.back(), 0.22, 1e-6);
  // Comparison slots exist only once seen.
  EXPECT_FALSE(h.has({Quantity::EstimateQ, 0, 2}));
  s.comparison[2].active = true;
  s.comparison[2].valid = true;
  s.comparison[2].q = core::Vec7::Constant(0.5);
  h.append(s);
  EXPECT_TRUE(h.has({Quantity::EstimateQ, 0, 2}));
  EXPECT_TRUE(h.slotSeen(2));
  EXPECT_FLOAT_EQ(h.value({Quantity::EstimateQ, 6, 2}, 250), 0.5f);
  EXPECT_EQ(signalName({Quantity::EstimateQ, 6, 2}), "cmp2_q7");
  EXPECT_EQ(signalName({Quantity::MeasuredQ, 0}), "qm1");
  const std::uint64_t gen = h.generation();
  h.clear();
  EXPECT_TRUE(h.empty());
  EXPECT_GT(h.generation(), gen);
}

// The paper scenario's noise (sigma = 0.1 rad) is not in the device description: connected from
// the console it runs with the paper's tuning, so the supervisor does not trip on the velocity of
// estimates that follow the noise (it does with the description's defaults, see CliRun).
TEST_F(ConsoleController, PaperScenarioConnectsWithThePapersTuningAndStaysEnabled) {
  EngineController c(session_);
  ASSERT_EQ(c.connectDevice(simSettings("paper", EngineMode::Stepped)).toStdString(), "");
  c.runCycles(500);
  c.refreshStatus();
  EXPECT_EQ(c.status().state, core::DeviceState::Enabled)
      << c.status().last_fault_text.toStdString();
  EXPECT_EQ(c.status().fault_count, 0u);
  const auto schema = c.engine()->estimatorParameters(-1);
  const auto values = c.engine()->estimatorParameterValues(-1);
  ASSERT_EQ(schema.size(), values.size());
  bool found = false;
  for (std::size_t i = 0; i < schema.size(); ++i) {
    if (schema[i].key == "sigma_q") {
      found = true;
      EXPECT_DOUBLE_EQ(values[i], 0.1);  // the paper's sigma, not the encoder-level default
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(ConsoleController, SteppedForceEstopResetTransitionsShowInStatusAndPanel) {
  EngineController c(session_);
  DevicePanel panel(c);
  panel.resize(1100, 700);
  panel.show();
  QSignalSpy acks(&c, &EngineController::commandFinished);
  ASSERT_EQ(c.connectDevice(simSettings("static", EngineMode::Stepped)).toStdString(), "");
  ASSERT_NE(c.engine(), nullptr);
  EXPECT_EQ(c.status().state, core::DeviceState::Enabled);
  EXPECT_FALSE(c.status().force_enabled);

  c.runCycles(250);
  EXPECT_EQ(c.history().size(), 250u);
  EXPECT_EQ(c.status().telemetry_received, 250u);
  EXPECT_EQ(c.status().telemetry_dropped, 0u);
  EXPECT_NEAR(c.history().time(249) - c.history().time(0), 249e-3, 1e-9);
  for (int j = 0; j < 7; ++j)
    EXPECT_EQ(c.latest().tau(j), 0.0) << "force is off";

  // A joint spring toward a set point away from the pose: a torque that cannot be zero.
  core::ControlParams p;
  p.spring_mode = core::SpringMode::Joint;
  p.joint_setpoint = c.latest().q_meas + core::Vec7::Constant(0.2);
  p.joint_stiffness = core::Vec7::Constant(0.4);
  ASSERT_TRUE(c.engine()->setControlParams(p).posted());
  ASSERT_EQ(c.enableForce(true).toStdString(), "");
  c.runCycles(5);
  ASSERT_GE(acks.count(), 1);
  EXPECT_EQ(acks.last().at(0).toString(), QStringLiteral("enable_force"));
  EXPECT_TRUE(acks.last().at(1).toBool()) << acks.last().at(2).toString().toStdString();
  EXPECT_TRUE(c.status().force_enabled);
  double max_tau = 0.0;
  for (int j = 0; j < 7; ++j)
    max_tau = std::max(max_tau, std::abs(c.latest().tau(j)));
  EXPECT_GT(max_tau, 0.01);
  auto* table = panel.findChild<QTableWidget*>(QStringLiteral("deviceJoints"));
  ASSERT_NE(table, nullptr);
  bool nonzero_shown = false;
  for (int j = 0; j < 7; ++j)
    nonzero_shown |= table->item(j, 1)->text().toDouble() != 0.0;
  EXPECT_TRUE(nonzero_shown);

  ASSERT_EQ(c.emergencyStop().toStdString(), "");
  c.runCycles(1);
  EXPECT_EQ(c.status().state, core::DeviceState::Fault);
  EXPECT_FALSE(c.status().force_enabled);
  ASSERT_TRUE(c.status().has_last_fault);
  EXPECT_EQ(c.status().last_fault.code, core::FaultCode::EStop);
  EXPECT_EQ(c.history().state(c.history().endSequence() - 1), core::DeviceState::Fault);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(c.latest().tau(j), 0.0) << "joint " << j + 1;
    EXPECT_EQ(table->item(j, 1)->text(), QStringLiteral("0.0000")) << "joint " << j + 1;
  }
  auto* state = panel.findChild<QLabel*>(QStringLiteral("deviceState"));
  auto* fault = panel.findChild<QLabel*>(QStringLiteral("deviceFault"));
  EXPECT_EQ(state->text(), QStringLiteral("FAULT"));
  EXPECT_TRUE(fault->text().contains(QStringLiteral("estop"))) << fault->text().toStdString();
  EXPECT_TRUE(fault->text().contains(QStringLiteral("Active")));

  // Force cannot come back while in fault; a reset returns to enabled with force off.
  ASSERT_EQ(c.enableForce(true).toStdString(), "");
  c.runCycles(1);
  EXPECT_FALSE(acks.last().at(1).toBool());
  EXPECT_FALSE(c.status().force_enabled);
  ASSERT_EQ(c.resetFault().toStdString(), "");
  c.runCycles(2);
  EXPECT_EQ(acks.last().at(0).toString(), QStringLiteral("reset_fault"));
  EXPECT_TRUE(acks.last().at(1).toBool()) << acks.last().at(2).toString().toStdString();
  EXPECT_EQ(c.status().state, core::DeviceState::Enabled);
  EXPECT_FALSE(c.status().force_enabled);
  EXPECT_EQ(state->text(), QStringLiteral("ENABLED"));
  EXPECT_TRUE(fault->text().contains(QStringLiteral("Last")));

  c.disconnectDevice();
  EXPECT_EQ(c.engine(), nullptr);
  EXPECT_EQ(c.status().state, core::DeviceState::Disconnected);
  EXPECT_EQ(c.emergencyStop(), QStringLiteral("not connected"));
}

TEST_F(ConsoleController, RealTimeWorkerDeliversTelemetryThroughTheTimer) {
  EngineController c(session_);
  QSignalSpy engine_changed(&c, &EngineController::engineChanged);
  ASSERT_EQ(c.connectDevice(simSettings("operator", EngineMode::RealTime)).toStdString(), "");
  EXPECT_EQ(engine_changed.count(), 1);
  ASSERT_TRUE(waitUntil(&c, [&] { return c.history().size() >= 300; }));
  EXPECT_GE(c.drains(), 1u);
  // Device time advances one period per sample.
  const TelemetryHistory& h = c.history();
  for (std::uint64_t s = h.firstSequence() + 1; s < h.endSequence(); ++s)
    ASSERT_NEAR(h.time(s) - h.time(s - 1), 1e-3, 1e-9) << s;
  EXPECT_TRUE(c.history().has({Quantity::TrueQ, 0}));
  EXPECT_FALSE(std::isnan(h.value({Quantity::TrueQ, 0}, h.endSequence() - 1)));
  ASSERT_TRUE(waitUntil(&c, [&] {
    c.refreshStatus();
    return c.status().achieved_rate_hz > 0.0;
  }));
  EXPECT_GT(c.status().achieved_rate_hz, 100.0);
  EXPECT_LT(c.status().achieved_rate_hz, 1100.0);
  EXPECT_TRUE(c.status().running);
  EXPECT_NE(c.status().scheduler, "not started");
  c.refreshStatus();
  EXPECT_LE(c.status().telemetry_received + c.status().telemetry_dropped, c.status().cycles);

  // Recording through the tool bar path: a CSV with the header and rows.
  QTemporaryDir dir;
  const QString file = dir.filePath(QStringLiteral("rec.csv"));
  ASSERT_EQ(c.startRecording(file).toStdString(), "");
  EXPECT_TRUE(c.status().recording);
  // The recorder drains on its own thread, which may lag the console's history on a loaded
  // machine: wait for its own row count rather than for the history.
  ASSERT_TRUE(waitUntil(&c, [&] {
    c.refreshStatus();
    return c.status().recording_rows > 100;
  }));
  c.stopRecording();
  EXPECT_FALSE(c.status().recording);
  EXPECT_GT(c.status().recording_rows, 50u);
  std::ifstream in(file.toStdString());
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,qm1,", 0), 0u) << header;

  // E-stop in real time: the next telemetry shows the fault and zero torque.
  ASSERT_EQ(c.emergencyStop().toStdString(), "");
  ASSERT_TRUE(waitUntil(&c, [&] { return c.latest().state == core::DeviceState::Fault; }));
  EXPECT_EQ(c.latest().tau, core::Vec7::Zero());
  c.disconnectDevice();
  EXPECT_EQ(engine_changed.count(), 2);
}

TEST_F(ConsoleController, BadSettingsAreRefusedWithTheReason) {
  EngineController c(session_);
  ConnectionSettings s = simSettings("static", EngineMode::Stepped);
  s.backend = "usb";
  QString error = c.connectDevice(s);
  EXPECT_TRUE(error.contains(QStringLiteral("usb"))) << error.toStdString();
  EXPECT_EQ(c.engine(), nullptr);
  s = simSettings("moon", EngineMode::Stepped);
  error = c.connectDevice(s);
  EXPECT_TRUE(error.contains(QStringLiteral("moon"))) << error.toStdString();
  s = simSettings("static", EngineMode::Stepped);
  s.config.options["bogus"] = "1";
  error = c.connectDevice(s);
  EXPECT_TRUE(error.contains(QStringLiteral("bogus"))) << error.toStdString();
  EXPECT_EQ(c.status().last_error, error);
}

TEST(JointReadoutTest, ProximityToTheNearerLimit) {
  const core::DeviceModel m;
  core::TelemetrySample s;
  const double lo = m.limits.lower(0);
  const double hi = m.limits.upper(0);
  s.q_meas(0) = 0.5 * (lo + hi);
  s.q_meas(1) = hi - core::degToRad(5.0);
  s.q_meas(2) = lo - core::degToRad(1.0);
  s.tau_motor(1) = 0.25;  // the motor torque: the torque written, on a replay the recorded
  const JointReadout mid = jointReadout(m, s, 0);
  EXPECT_NEAR(mid.proximity, 0.0, 1e-12);
  EXPECT_NEAR(mid.margin_deg, core::radToDeg(0.5 * (hi - lo)), 1e-9);
  const JointReadout near = jointReadout(m, s, 1);
  EXPECT_TRUE(near.nearer_upper);
  EXPECT_NEAR(near.margin_deg, 5.0, 1e-9);
  EXPECT_NEAR(near.proximity,
              1.0 - 5.0 / core::radToDeg(0.5 * (m.limits.upper(1) - m.limits.lower(1))), 1e-12);
  EXPECT_DOUBLE_EQ(near.torque, 0.25);
  const JointReadout beyond = jointReadout(m, s, 2);
  EXPECT_FALSE(beyond.nearer_upper);
  EXPECT_NEAR(beyond.margin_deg, -1.0, 1e-9);
  EXPECT_DOUBLE_EQ(beyond.proximity, 1.0);
}

TEST(FaultTextTest, ReasonsInConsoleUnits) {
  core::FaultInfo f;
  f.code = core::FaultCode::JointLimit;
  f.joint = 1;
  f.value = core::degToRad(93.25);
  f.limit = core::degToRad(93.0);
  f.t = 1.5;
  f.text = core::describe(f.code);
  const QString text = describeFault(f);
  EXPECT_TRUE(text.startsWith(QStringLiteral("joint 2: "))) << text.toStdString();
  EXPECT_TRUE(text.contains(QStringLiteral("93.2\u00b0")) ||
              text.contains(QStringLiteral("93.3\u00b0")))
      << text.toStdString();
  EXPECT_TRUE(text.contains(QStringLiteral("limit 93.0\u00b0"))) << text.toStdString();
  EXPECT_TRUE(text.contains(QStringLiteral("t = 1.500 s")));
  EXPECT_EQ(describeFault(core::FaultInfo{}), QStringLiteral("no fault"));
}

}  // namespace
}  // namespace hapticon::ui
