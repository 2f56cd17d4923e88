// SPDX-License-Identifier: MIT
// The Device panel's CANopen section: the bus load it shows against the closed-form figures of
// canopen.md (47 + 8n bits unstuffed, 55 + 10n worst case per classic frame of n data bytes),
// refusal over the limit with the figure, and end to end: connecting through the form to the
// drive emulator over unix: sockets until the drive table shows every drive in Operation
// enabled, with the CAN monitor decoding the live frames and an injected EMCY in the table.
#include <gtest/gtest.h>

#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>
#include <atomic>
#include <filesystem>
#include <memory>
#include <thread>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/ui/can/can_drive_table.hpp"
#include "hapticon/ui/can/can_link.hpp"
#include "hapticon/ui/can/can_monitor_panel.hpp"
#include "hapticon/ui/can/can_settings_form.hpp"
#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

core::DeviceModel canopenModel() {
  const std::filesystem::path ref = core::referenceDevicePath();
  return core::loadDeviceModel((ref.parent_path() / "reference-canopen.json").string());
}

// Bits of one classic CAN frame with n data bytes (11-bit id), canopen.md.
double bitsUnstuffed(int n) {
  return 47.0 + 8.0 * n;
}
double bitsWorst(int n) {
  return 55.0 + 10.0 * n;
}

class CanDevicePanel : public ::testing::Test {
 protected:
  CanDevicePanel()
      : session_((test::qtApp(), canopenModel())), controller_(session_), panel_(controller_) {}
  CanopenSettingsForm& form() { return *panel_.canopenForm(); }

  DeviceSession session_;
  EngineController controller_;
  DevicePanel panel_;
};

TEST_F(CanDevicePanel, FormLoadMatchesTheClosedFormTable) {
  CanopenSettingsForm& f = form();
  ASSERT_TRUE(panel_.selectBackend(QStringLiteral("canopen")));
  EXPECT_EQ(panel_.currentForm(), &f);
  // The description: can0 classic with J1..J3, can1 CAN FD with J4..J7.
  EXPECT_EQ(f.busCount(), 2);

  // Row 1 of canopen.md: six drives on one classic 1 Mbit/s bus at 1 kHz, SYNC + 6 TPDO
  // (position 4 B + statusword 2 B) + 6 RPDO (torque 2 B + controlword 2 B).
  f.setBitrate(0, 1000000, 0);
  f.setBitrate(1, 1000000, 0);
  for (int j = 0; j < 7; ++j)
    f.setJoint(j, j < 6 ? 0 : 1, j + 1);
  f.setPdoLayout(CanopenSettingsForm::LayoutStandard);
  f.setRate(1000.0);
  f.setLoadLimitPercent(80);
  std::vector<device::BusLoad> loads = f.busLoads();
  ASSERT_EQ(loads.size(), 2u);
  const double six_unstuffed =
      (bitsUnstuffed(0) + 6 * bitsUnstuffed(6) + 6 * bitsUnstuffed(4)) * 1000.0 / 1e6;  // 1.091
  const double six_worst = (bitsWorst(0) + 6 * bitsWorst(6) + 6 * bitsWorst(4)) * 1000.0 / 1e6;
  EXPECT_NEAR(loads[0].load_unstuffed, six_unstuffed, 1e-9);
  EXPECT_NEAR(loads[0].load_worst, six_worst, 1e-9);
  EXPECT_NEAR(six_unstuffed, 1.09,
              0.0051);                   // canopen.md: 109 % (the table rounds to whole percent)
  EXPECT_NEAR(six_worst, 1.32, 0.0051);  // 132 %
  EXPECT_EQ(loads[0].frames_per_cycle, 13);
  EXPECT_TRUE(loads[0].over_limit);
  // The same as the device layer computes for the form's mapping.
  const std::vector<device::BusLoad> direct = device::computeBusLoad(f.mapping(), 1000.0);
  EXPECT_DOUBLE_EQ(direct[0].load_worst, loads[0].load_worst);
  // Shown with the figure, and Connect refused with it.
  const QString text = f.loadText();
  EXPECT_TRUE(text.contains(QStringLiteral("109.1 %"))) << text.toStdString();
  EXPECT_TRUE(text.contains(QStringLiteral("131.5 %"))) << text.toStdString();
  EXPECT_TRUE(text.contains(QStringLiteral("over the 80 % limit"))) << text.toStdString();
  ConnectionSettings s;
  const QString refused = f.fill(s);
  EXPECT_TRUE(refused.contains(QStringLiteral("131.5"))) << refused.toStdString();
  EXPECT_EQ(panel_.connectSelected(), refused);
  EXPECT_EQ(controller_.engine(), nullptr);

  // Row 2: the same split over two buses (3 drives each); J7 on a third bus.
  f.setBusCount(3);
  for (int j = 0; j < 7; ++j)
    f.setJoint(j, j / 3, j + 1);
  loads = f.busLoads();
  ASSERT_EQ(loads.size(), 3u);
  const double three_unstuffed =
      (bitsUnstuffed(0) + 3 * bitsUnstuffed(6) + 3 * bitsUnstuffed(4)) * 1000.0 / 1e6;
  const double three_worst = (bitsWorst(0) + 3 * bitsWorst(6) + 3 * bitsWorst(4)) * 1000.0 / 1e6;
  EXPECT_NEAR(three_unstuffed, 0.57, 0.0051);  // 57 %
  EXPECT_NEAR(three_worst, 0.69, 0.0051);      // 69 %
  for (int b = 0; b < 2; ++b) {
    EXPECT_NEAR(loads[std::size_t(b)].load_unstuffed, three_unstuffed, 1e-9);
    EXPECT_NEAR(loads[std::size_t(b)].load_worst, three_worst, 1e-9);
    EXPECT_FALSE(loads[std::size_t(b)].over_limit);
  }
  EXPECT_NEAR(loads[2].load_unstuffed,
              (bitsUnstuffed(0) + bitsUnstuffed(6) + bitsUnstuffed(4)) * 1000.0 / 1e6, 1e-9);
  f.setEndpoints({QStringLiteral("unix:/tmp/a"), QStringLiteral("unix:/tmp/b"),
                  QStringLiteral("unix:/tmp/c")});
  ConnectionSettings ok;
  EXPECT_EQ(f.fill(ok), QString());
  EXPECT_EQ(ok.backend, "canopen");
  EXPECT_EQ(ok.config.options.at("can"), "unix:/tmp/a,unix:/tmp/b,unix:/tmp/c");
  const device::CanopenMapping sent =
      device::parseCanMapping(ok.config.options.at("mapping_json"), "test");
  ASSERT_EQ(sent.buses.size(), 3u);
  EXPECT_EQ(sent.buses[1].drives.size(), 3u);
  EXPECT_EQ(sent.buses[1].drives[0].joint, 3);
  // The scaling of the description stays: J4's rated torque is 0.15 N·m there.
  EXPECT_DOUBLE_EQ(sent.buses[1].drives[0].rated_torque, 0.15);

  // Row 3: position-only TPDO + torque-only RPDO on one bus (statusword and controlword on
  // change, not cyclic).
  f.setBusCount(2);
  for (int j = 0; j < 7; ++j)
    f.setJoint(j, j < 6 ? 0 : 1, j + 1);
  f.setPdoLayout(CanopenSettingsForm::LayoutMinimal);
  loads = f.busLoads();
  const double min_unstuffed =
      (bitsUnstuffed(0) + 6 * bitsUnstuffed(4) + 6 * bitsUnstuffed(2)) * 1000.0 / 1e6;
  const double min_worst = (bitsWorst(0) + 6 * bitsWorst(4) + 6 * bitsWorst(2)) * 1000.0 / 1e6;
  EXPECT_NEAR(min_unstuffed, 0.90, 0.0051);  // 90 %
  EXPECT_NEAR(min_worst, 1.08, 0.0051);      // 108 %
  EXPECT_NEAR(loads[0].load_unstuffed, min_unstuffed, 1e-9);
  EXPECT_NEAR(loads[0].load_worst, min_worst, 1e-9);
  // At 500 Hz the same bus fits (worst case 53.8 % < 80 %).
  f.setRate(500.0);
  EXPECT_NEAR(f.busLoads()[0].load_worst, min_worst / 2.0, 1e-9);
  EXPECT_FALSE(f.busLoads()[0].over_limit);
  EXPECT_FALSE(f.loadText().contains(QStringLiteral("over the")));
}

TEST_F(CanDevicePanel, BadFormSettingsAreRefusedWithTheReason) {
  CanopenSettingsForm& f = form();
  f.setEndpoints({QStringLiteral("unix:/tmp/a"), QString()});
  ConnectionSettings s;
  EXPECT_TRUE(f.fill(s).contains(QStringLiteral("no endpoint"))) << f.fill(s).toStdString();
  f.setEndpoints({QStringLiteral("unix:/tmp/a"), QStringLiteral("unix:/tmp/b")});
  f.setJoint(1, 0, 1);  // J2 on node 1 of can0, like J1
  EXPECT_TRUE(f.fill(s).contains(QStringLiteral("used twice"))) << f.fill(s).toStdString();
  f.setJoint(1, 0, 2);
  for (int j = 0; j < 7; ++j)
    f.setJoint(j, 0, j + 1);  // can1 left without drives
  EXPECT_TRUE(f.fill(s).contains(QStringLiteral("no drives"))) << f.fill(s).toStdString();
}

// The drive emulator listening on unix: sockets in this process, as hapticon-devsim does.
class UnixEmulator {
 public:
  UnixEmulator(const core::DeviceModel& model, const QString& dir) {
    const device::CanopenMapping mapping = device::canMappingOf(model);
    device::EmulatorOptions eo;
    eo.scenario = "static";
    eo.seed = 5;
    eo.lockstep = true;
    emulator_ = std::make_unique<device::DriveEmulator>(model, mapping, eo);
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      const std::string path = (dir + QStringLiteral("/hc%1").arg(b)).toStdString();
      listeners_.push_back(std::make_unique<device::UnixCanListener>(path));
      endpoints_ << QString::fromStdString("unix:" + path);
    }
    // The master connects from the GUI thread; accept and start the emulator meanwhile.
    acceptor_ = std::thread([this] {
      for (std::size_t b = 0; b < listeners_.size(); ++b) {
        auto ch = listeners_[b]->accept(20.0);
        if (!ch) return;
        emulator_->attach(b, std::move(ch));
      }
      emulator_->start();
      started_ = true;
    });
  }
  ~UnixEmulator() {
    if (acceptor_.joinable()) acceptor_.join();
    emulator_->stop();
  }
  const QStringList& endpoints() const { return endpoints_; }
  device::DriveEmulator& emulator() { return *emulator_; }
  void waitStarted() {
    if (acceptor_.joinable()) acceptor_.join();
  }
  bool started() const { return started_; }

 private:
  std::unique_ptr<device::DriveEmulator> emulator_;
  std::vector<std::unique_ptr<device::UnixCanListener>> listeners_;
  QStringList endpoints_;
  std::thread acceptor_;
  std::atomic<bool> started_{false};
};

template <typename Pred>
bool waitFor(Pred pred, int timeout_ms = 20000) {
  return QTest::qWaitFor(pred, timeout_ms);  // processes events until pred() or the timeout
}

TEST_F(CanDevicePanel, ConnectsToTheEmulatorOverUnixSocketsAndShowsTheDrives) {
  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  UnixEmulator emu(session_.model(), dir.path());
  CanMonitorPanel monitor(canopenLink(controller_), 20000);
  ASSERT_TRUE(panel_.selectBackend(QStringLiteral("canopen")));
  form().setEndpoints(emu.endpoints());
  form().setLockstep(true);
  form().setRate(1000.0);
  ASSERT_EQ(panel_.connectSelected(), QString());
  emu.waitStarted();
  ASSERT_TRUE(emu.started());
  ASSERT_NE(controller_.engine(), nullptr);
  CanopenLink& link = canopenLink(controller_);
  ASSERT_TRUE(link.active());
  CanDriveTableModel& table = panel_.driveTable();
  const QString enabled =
      QString::fromLatin1(device::canopen::toString(device::canopen::DriveState::OperationEnabled));
  const bool all_enabled = waitFor([&] {
    if (table.rowCount() != 7) return false;
    for (int r = 0; r < 7; ++r)
      if (table.text(r, CanDriveTableModel::ColCia402) != enabled) return false;
    return true;
  });
  ASSERT_TRUE(all_enabled) << "row 1: "
                           << table.text(0, CanDriveTableModel::ColCia402).toStdString();
  for (int r = 0; r < 7; ++r) {
    SCOPED_TRACE("row " + std::to_string(r));
    EXPECT_EQ(table.text(r, CanDriveTableModel::ColNmt), QStringLiteral("operational"));
    EXPECT_EQ(table.text(r, CanDriveTableModel::ColNode),
              QStringLiteral("%1 / %2").arg(r < 3 ? "can0" : "can1").arg(r + 1));
    EXPECT_EQ(table.text(r, CanDriveTableModel::ColEmcy), QStringLiteral("none"));
    bool ok = false;
    const double age = table.text(r, CanDriveTableModel::ColHeartbeat).toDouble(&ok);
    EXPECT_TRUE(ok);
    EXPECT_GE(age, 0.0);
    EXPECT_LT(age, 50.0);  // within the consumer timeout, or the master would have faulted
  }
  // The monitor got the live frames and decodes them: SYNCs and node 1's TPDO1.
  ASSERT_TRUE(waitFor([&] { return monitor.model().rowCount() > 100; }));
  CanFrameFilter node1_tpdo;
  node1_tpdo.node = 1;
  node1_tpdo.groups = 0;
  node1_tpdo.setGroup(CanServiceGroup::Tpdo, true);
  monitor.model().setFilter(node1_tpdo);
  ASSERT_GT(monitor.model().rowCount(), 0);
  const device::TimedFrame& tpdo = monitor.model().frameAt(monitor.model().rowCount() - 1);
  EXPECT_EQ(tpdo.frame.id, device::canopen::tpdoCobId(1, 1));
  EXPECT_FALSE(tpdo.tx);
  EXPECT_EQ(monitor.model().data(monitor.model().index(0, CanMonitorModel::ColMeaning)).toString(),
            QString::fromStdString(device::canopen::decodeFrame(monitor.model().frameAt(0).frame)));
  EXPECT_EQ(monitor.model().busNames(), (std::vector<std::string>{"can0", "can1"}));

  // An EMCY from J3's drive: the table names its code and text, the drive is in fault.
  emu.emulator().raiseEmcy(2, 0x4310);
  const QString emcy_text = QString::fromUtf8(device::canopen::emcyText(0x4310));
  ASSERT_TRUE(waitFor([&] {
    return table.text(2, CanDriveTableModel::ColEmcy).startsWith(QStringLiteral("0x4310"));
  }));
  EXPECT_TRUE(table.text(2, CanDriveTableModel::ColEmcy).contains(emcy_text));
  EXPECT_TRUE(waitFor([&] { return controller_.status().state == core::DeviceState::Fault; }));
  controller_.disconnectDevice();
  EXPECT_FALSE(link.active());
}

TEST_F(CanDevicePanel, MissedSyncsAreAnOptionAndAColumnPerDrive) {
  CanopenSettingsForm& f = form();
  f.setEndpoints({QStringLiteral("unix:/tmp/hc_form_a"), QStringLiteral("unix:/tmp/hc_form_b")});
  ConnectionSettings cs;
  ASSERT_EQ(f.fill(cs), QString());
  EXPECT_EQ(cs.config.options.count("max_missed"), 0u);  // the backend's default: 2 ms
  f.setMaxMissed(3);
  ASSERT_EQ(f.fill(cs), QString());
  EXPECT_EQ(cs.config.options.at("max_missed"), "3");

  device::CanopenStatus st;
  st.drive_count = 7;
  st.max_missed = 2;
  for (int j = 0; j < 7; ++j) {
    st.drives[static_cast<std::size_t>(j)].joint = j;
    st.drives[static_cast<std::size_t>(j)].node_id = j + 1;
  }
  device::DriveStatusView& d = st.drives[4];
  d.missed_tpdos = 5;
  d.late_tpdos = 3;
  d.longest_gap = 2;
  d.longest_gap_s = 2 * 0.0005;  // at 2 kHz
  d.missed_run = 1;
  CanDriveTableModel table;
  table.setStatus(st, {"can0", "can1"}, true);
  EXPECT_EQ(table.text(0, CanDriveTableModel::ColMissed), QStringLiteral("0"));
  EXPECT_EQ(table.text(4, CanDriveTableModel::ColMissed), QStringLiteral("5 (gap 2, 1.0 ms)"));
  const QString tip =
      table.data(table.index(4, CanDriveTableModel::ColMissed), Qt::ToolTipRole).toString();
  EXPECT_TRUE(tip.contains(QStringLiteral("3 of them answered late"))) << tip.toStdString();
  EXPECT_TRUE(tip.contains(QStringLiteral("now 1 in a row; tolerated 2"))) << tip.toStdString();
  EXPECT_EQ(table.headerData(CanDriveTableModel::ColMissed, Qt::Horizontal, Qt::DisplayRole),
            QStringLiteral("Missed SYNCs"));
}

}  // namespace
}  // namespace hapticon::ui
