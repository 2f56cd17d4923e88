// SPDX-License-Identifier: MIT
// The CAN monitor: its model's filters (by node and by service), the bound on kept frames and
// rows, pause, frame rates, candump export -> import round trip and the error of a malformed log.
#include <gtest/gtest.h>

#include <QFile>
#include <QLabel>
#include <QTemporaryDir>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/ui/can/can_link.hpp"
#include "hapticon/ui/can/can_monitor_model.hpp"
#include "hapticon/ui/can/can_monitor_panel.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

using device::CanFrame;
using device::TimedFrame;

TimedFrame tf(double t, std::uint32_t id, std::initializer_list<std::uint8_t> bytes,
              std::uint8_t bus = 0) {
  TimedFrame f;
  f.t = t;
  f.bus = bus;
  f.frame = device::makeFrame(id, bytes);
  return f;
}

// One frame of each kind; which of them each filter keeps is worked out by hand below.
std::vector<TimedFrame> mixedFrames() {
  std::vector<TimedFrame> v;
  v.push_back(tf(0.000, 0x000, {0x01, 0x00}));                          // 0 NMT start all
  v.push_back(tf(0.001, 0x000, {0x01, 0x03}));                          // 1 NMT start node 3
  v.push_back(tf(0.002, 0x080, {}));                                    // 2 SYNC
  v.push_back(tf(0.003, 0x183, {1, 2, 3, 4, 0x27, 0x02}));              // 3 TPDO1 node 3
  v.push_back(tf(0.004, 0x205, {0x10, 0x00, 0x0F, 0x00}));              // 4 RPDO1 node 5
  v.push_back(tf(0.005, 0x082, {0x10, 0x43, 0x08, 0, 0, 0, 0, 0}));     // 5 EMCY node 2
  v.push_back(tf(0.006, 0x704, {0x05}));                                // 6 heartbeat node 4
  v.push_back(tf(0.007, 0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));  // 7 SDO request node 1
  v.push_back(tf(0.008, 0x581, {0x4B, 0x41, 0x60, 0x00, 0x27, 0x02, 0, 0}));  // 8 SDO resp 1
  v.push_back(tf(0.009, 0x303, {0x00, 0x00}, 1));                             // 9 RPDO2 node 3
  TimedFrame err = tf(0.010, 0x040, {0, 0, 0, 0, 0, 0, 0, 0});
  err.frame.flags |= CanFrame::kError;
  v.push_back(err);  // 10 error frame (bus-off)
  return v;
}

std::vector<std::uint32_t> shownIds(const CanMonitorModel& m) {
  std::vector<std::uint32_t> ids;
  for (const TimedFrame& f : m.shownFrames())
    ids.push_back(f.frame.id);
  return ids;
}

TEST(CanMonitorModel, FiltersByNodeAndService) {
  CanMonitorModel m(100);
  m.append(mixedFrames());
  EXPECT_EQ(m.rowCount(), 11);

  CanFrameFilter node3;
  node3.node = 3;  // its TPDO and RPDO2, the NMT start of all nodes and of node 3
  m.setFilter(node3);
  EXPECT_EQ(shownIds(m), (std::vector<std::uint32_t>{0x000, 0x000, 0x183, 0x303}));

  CanFrameFilter sdo;
  sdo.groups = 0;
  sdo.setGroup(CanServiceGroup::Sdo, true);  // requests and responses
  m.setFilter(sdo);
  EXPECT_EQ(shownIds(m), (std::vector<std::uint32_t>{0x601, 0x581}));

  CanFrameFilter broadcasts;
  broadcasts.node = 0;
  m.setFilter(broadcasts);
  EXPECT_EQ(shownIds(m), (std::vector<std::uint32_t>{0x000, 0x000, 0x080}));

  CanFrameFilter pdo_node5;
  pdo_node5.node = 5;
  pdo_node5.groups = 0;
  pdo_node5.setGroup(CanServiceGroup::Tpdo, true);
  pdo_node5.setGroup(CanServiceGroup::Rpdo, true);
  m.setFilter(pdo_node5);
  EXPECT_EQ(shownIds(m), (std::vector<std::uint32_t>{0x205}));

  CanFrameFilter no_sync_hb;
  no_sync_hb.setGroup(CanServiceGroup::Sync, false);
  no_sync_hb.setGroup(CanServiceGroup::Heartbeat, false);
  no_sync_hb.setGroup(CanServiceGroup::Error, false);
  m.setFilter(no_sync_hb);
  EXPECT_EQ(m.rowCount(), 8);
  // Frames arriving later pass the same filter.
  m.append({tf(0.02, 0x080, {}), tf(0.021, 0x184, {0, 0, 0, 0, 0x27, 0x02})});
  EXPECT_EQ(m.rowCount(), 9);
  EXPECT_EQ(m.frameAt(8).frame.id, 0x184u);
  // The decoded meaning and the data bytes are what the row shows.
  const QString meaning = m.data(m.index(8, CanMonitorModel::ColMeaning)).toString();
  EXPECT_EQ(meaning.toStdString(), device::canopen::decodeFrame(m.frameAt(8).frame));
  EXPECT_EQ(m.data(m.index(8, CanMonitorModel::ColData)).toString(),
            QStringLiteral("00 00 00 00 27 02"));
  EXPECT_EQ(m.data(m.index(8, CanMonitorModel::ColId)).toString(), QStringLiteral("184"));
}

TEST(CanMonitorModel, StaysBoundedAndEvictsTheOldest) {
  CanMonitorModel m(100);
  // 1000 frames: even k a SYNC, odd k a TPDO1 of node 1 carrying k; batches of 37.
  std::vector<TimedFrame> batch;
  for (int k = 0; k < 1000; ++k) {
    batch.push_back(k % 2 == 0 ? tf(1e-3 * k, 0x080, {})
                               : tf(1e-3 * k, 0x181,
                                    {std::uint8_t(k & 0xFF), std::uint8_t(k >> 8), 0, 0, 0x27, 2}));
    if (batch.size() == 37 || k == 999) {
      m.append(batch);
      batch.clear();
      EXPECT_LE(m.rowCount(), 100);
    }
  }
  EXPECT_EQ(m.keptCount(), 100u);
  EXPECT_EQ(m.rowCount(), 100);
  EXPECT_EQ(m.evicted(), 900u);
  EXPECT_DOUBLE_EQ(m.frameAt(0).t, 0.9);  // frame 900 is the oldest kept
  CanFrameFilter tpdo;
  tpdo.groups = 0;
  tpdo.setGroup(CanServiceGroup::Tpdo, true);
  m.setFilter(tpdo);
  ASSERT_EQ(m.rowCount(), 50);  // the odd ones of 900..999
  EXPECT_EQ(m.frameAt(0).frame.data[0] | (m.frameAt(0).frame.data[1] << 8), 901);
  // One batch larger than the capacity keeps its newest frames.
  std::vector<TimedFrame> big;
  for (int k = 0; k < 250; ++k)
    big.push_back(tf(2.0 + 1e-3 * k, 0x181, {std::uint8_t(k), 0, 0, 0, 0x27, 2}));
  m.append(big);
  EXPECT_EQ(m.keptCount(), 100u);
  EXPECT_EQ(m.rowCount(), 100);
  EXPECT_EQ(m.frameAt(0).frame.data[0], 150);
  EXPECT_EQ(m.frameAt(99).frame.data[0], 249);
}

TEST(CanMonitorModel, PauseHoldsFramesAndResumeShowsThem) {
  CanMonitorModel m(50);
  m.append({tf(0.0, 0x080, {}), tf(0.001, 0x080, {})});
  m.setPaused(true);
  std::vector<TimedFrame> more;
  for (int k = 0; k < 70; ++k)
    more.push_back(tf(0.01 + 1e-3 * k, 0x181, {std::uint8_t(k), 0, 0, 0, 0x27, 2}));
  m.append(more);
  EXPECT_EQ(m.rowCount(), 2);  // frozen
  EXPECT_EQ(m.pendingCount(), 50u);
  EXPECT_EQ(m.pendingDropped(), 20u);
  m.setPaused(false);
  EXPECT_EQ(m.rowCount(), 50);
  EXPECT_EQ(m.frameAt(0).frame.data[0], 20);  // the oldest 20 waiting ones were dropped
  EXPECT_EQ(m.frameAt(49).frame.data[0], 69);
}

TEST(CanMonitorModel, RatesPerBusAndServiceOverTheNewestSecond) {
  CanMonitorModel m(10000);
  // 3 s: SYNC every 1 ms on bus 0, a TPDO every 2 ms on bus 1, a heartbeat every 10 ms on bus 1.
  std::vector<TimedFrame> v;
  for (int k = 0; k < 3000; ++k) {
    const double t = 100.0 + 1e-3 * k;
    v.push_back(tf(t, 0x080, {}, 0));
    if (k % 2 == 0) v.push_back(tf(t, 0x182, {0, 0, 0, 0, 0x27, 2}, 1));
    if (k % 10 == 0) v.push_back(tf(t, 0x702, {0x05}, 1));
  }
  m.append(v);
  const CanRateMeter& r = m.rates();
  EXPECT_NEAR(r.rate(0, CanServiceGroup::Sync), 1000.0, 1.5);
  EXPECT_NEAR(r.rate(1, CanServiceGroup::Tpdo), 500.0, 1.5);
  EXPECT_NEAR(r.rate(1, CanServiceGroup::Heartbeat), 100.0, 1.5);
  EXPECT_EQ(r.rate(0, CanServiceGroup::Tpdo), 0.0);
  EXPECT_NEAR(r.busRate(1), 600.0, 3.0);
}

std::vector<TimedFrame> randomFrames(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<TimedFrame> v;
  const int fd_lengths[] = {0, 5, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int k = 0; k < n; ++k) {
    TimedFrame f;
    f.t = 1700000000.0 + 1e-6 * double(k * 137 + byte(rng));  // whole microseconds
    f.bus = std::uint8_t(k == 0 ? 0 : byte(rng) % 2);
    const int kind = byte(rng) % 5;
    CanFrame& c = f.frame;
    if (kind == 0) {  // classic, standard id
      c.id = std::uint32_t(byte(rng) * 8 + byte(rng) % 8) & 0x7FF;
      c.len = std::uint8_t(byte(rng) % 9);
    } else if (kind == 1) {  // extended id
      c.flags = CanFrame::kExtended;
      c.id = (std::uint32_t(byte(rng)) << 21 | std::uint32_t(byte(rng)) << 13 |
              std::uint32_t(byte(rng)) << 5 | std::uint32_t(byte(rng) % 32)) &
             0x1FFFFFFF;
      c.len = std::uint8_t(byte(rng) % 9);
    } else if (kind == 2) {  // CAN FD, with or without bit-rate switch
      c.flags = std::uint8_t(CanFrame::kFd | (byte(rng) % 2 ? CanFrame::kBrs : 0));
      c.id = std::uint32_t(0x180 + byte(rng) % 0x80);
      c.len = std::uint8_t(fd_lengths[byte(rng) % 10]);
    } else if (kind == 3) {  // remote request
      c.flags = CanFrame::kRtr;
      c.id = std::uint32_t(0x700 + byte(rng) % 0x80);
      c.len = 0;
    } else {  // error frame
      c.flags = CanFrame::kError;
      c.id = std::uint32_t(0x040);
      c.len = 8;
    }
    for (int i = 0; i < c.len; ++i)
      c.data[std::size_t(i)] = std::uint8_t(byte(rng));
    v.push_back(f);
  }
  return v;
}

TEST(CanMonitorModel, CandumpExportImportRoundTripIsIdentical) {
  CanMonitorModel a(2000);
  a.setBusNames({"can0", "can1"});
  const std::vector<TimedFrame> frames = randomFrames(42, 1500);
  a.append(frames);
  const std::string text = a.exportCandump();
  ASSERT_FALSE(text.empty());
  CanMonitorModel b(2000);
  ASSERT_EQ(b.importCandump(text), QString());
  EXPECT_EQ(b.busNames(), (std::vector<std::string>{"can0", "can1"}));
  EXPECT_EQ(b.exportCandump(), text);
  const std::vector<TimedFrame> back = b.shownFrames();
  ASSERT_EQ(back.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    EXPECT_NEAR(back[i].t, frames[i].t, 1e-6);
    EXPECT_EQ(back[i].bus, frames[i].bus);
    EXPECT_EQ(back[i].frame.id, frames[i].frame.id);
    EXPECT_EQ(back[i].frame.len, frames[i].frame.len);
    EXPECT_EQ(back[i].frame.flags, frames[i].frame.flags);
    for (int k = 0; k < frames[i].frame.len; ++k)
      EXPECT_EQ(back[i].frame.data[std::size_t(k)], frames[i].frame.data[std::size_t(k)]);
  }
  // The export holds only what the filter shows.
  CanFrameFilter only_bus_traffic;
  only_bus_traffic.groups = 0;
  only_bus_traffic.setGroup(CanServiceGroup::Error, true);
  a.setFilter(only_bus_traffic);
  CanMonitorModel c(2000);
  ASSERT_EQ(c.importCandump(a.exportCandump()), QString());
  EXPECT_EQ(c.keptCount(), std::size_t(a.rowCount()));
  for (const TimedFrame& f : c.shownFrames())
    EXPECT_TRUE(f.frame.error());
}

TEST(CanMonitorModel, MalformedImportNamesTheLineAndChangesNothing) {
  CanMonitorModel m(100);
  m.append(mixedFrames());
  const std::string text =
      "(1700000000.000100) can0 080#\n"
      "(1700000000.000200) can0 181#0102030427020000\n"
      "\n"
      "(1700000000.000300) can1 18G#00\n";  // line 4: 'G' is not hex
  const QString error = m.importCandump(text);
  EXPECT_TRUE(error.contains(QStringLiteral("line 4"))) << error.toStdString();
  EXPECT_TRUE(error.contains(QStringLiteral("hex"))) << error.toStdString();
  EXPECT_EQ(m.rowCount(), 11);  // unchanged
  const QString bad_time = m.importCandump("(17000x0000.1) can0 080#\n");
  EXPECT_TRUE(bad_time.contains(QStringLiteral("line 1"))) << bad_time.toStdString();
}

TEST(CanMonitorPanel, ImportShowsALogOfflineAndReportsAMalformedOne) {
  test::qtApp();
  test::QtWarningGuard warnings;
  DeviceSession session(core::DeviceModel{});
  EngineController controller(session);
  CanMonitorPanel panel(canopenLink(controller), 1000);
  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  CanMonitorModel source(1000);
  source.setBusNames({"can0", "can1"});
  source.append(mixedFrames());
  const QString good = dir.filePath(QStringLiteral("good.log"));
  {
    QFile f(good);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    const std::string text = source.exportCandump();
    f.write(text.data(), qint64(text.size()));
  }
  ASSERT_EQ(panel.importFrom(good), QString());
  EXPECT_TRUE(panel.offline());
  EXPECT_EQ(panel.model().rowCount(), 11);
  EXPECT_TRUE(panel.sourceText().contains(QStringLiteral("good.log")));
  panel.setNodeFilter(3);
  EXPECT_EQ(panel.model().rowCount(), 4);
  panel.setNodeFilter(-1);
  panel.setGroupFilter(CanServiceGroup::Sync, false);
  EXPECT_EQ(panel.model().rowCount(), 10);
  // Export of the filtered view, re-imported, gives the same frames.
  const QString out = dir.filePath(QStringLiteral("out.log"));
  ASSERT_EQ(panel.exportTo(out), QString());
  const QString bad = dir.filePath(QStringLiteral("bad.log"));
  {
    QFile f(bad);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    f.write("(1700000000.000100) can0 080#\n(1700000000.000200) can0 181#0102030\n");
  }
  const QString error = panel.importFrom(bad);
  EXPECT_TRUE(error.contains(QStringLiteral("bad.log"))) << error.toStdString();
  EXPECT_TRUE(error.contains(QStringLiteral("line 2"))) << error.toStdString();
  auto* label = panel.findChild<QLabel*>(QStringLiteral("canError"));
  ASSERT_NE(label, nullptr);
  EXPECT_TRUE(label->text().contains(QStringLiteral("line 2")));
  EXPECT_EQ(panel.model().rowCount(), 10);  // the good log is still shown
  ASSERT_EQ(panel.importFrom(out), QString());
  EXPECT_EQ(panel.model().rowCount(), 10);
  panel.backToLive();
  EXPECT_FALSE(panel.offline());
  EXPECT_EQ(panel.model().rowCount(), 0);
  EXPECT_EQ(panel.importFrom(dir.filePath(QStringLiteral("missing.log"))).isEmpty(), false);
  EXPECT_TRUE(warnings.warnings().isEmpty()) << warnings.warnings().join('\n').toStdString();
}

}  // namespace
}  // namespace hapticon::ui
