// SPDX-License-Identifier: MIT
// CANopen protocol pieces: bus load (canopen.md's table), mapping validation, decoders, candump,
// the transport's framing, and a long seeded fuzz of every decoder and the master's receive path.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device {
namespace {

using namespace canopen;

core::DeviceModel canopenModel() {
  const std::filesystem::path ref = core::referenceDevicePath();
  return core::loadDeviceModel((ref.parent_path() / "reference-canopen.json").string());
}

CanopenMapping sixDrives(int buses, bool position_only) {
  CanopenMapping m = canMappingOf(canopenModel());
  std::vector<DriveMapping> all;
  for (const auto& b : m.buses)
    for (const auto& d : b.drives)
      all.push_back(d);
  all.resize(6);
  m.buses.assign(static_cast<std::size_t>(buses), BusMapping{});
  for (std::size_t i = 0; i < all.size(); ++i)
    m.buses[i % static_cast<std::size_t>(buses)].drives.push_back(all[i]);
  if (position_only) {
    m.tpdos = {PdoSpec{1, true, {PdoObject::PositionActual}},
               PdoSpec{2, false, {PdoObject::Statusword}}};
    m.rpdos = {PdoSpec{1, true, {PdoObject::TargetTorque}},
               PdoSpec{2, false, {PdoObject::Controlword}}};
  }
  return m;
}

double percent(double fraction) {
  return std::round(100.0 * fraction);
}

TEST(CanBusLoad, ReproducesTheTableOfCanopenMd) {
  // One bus, six drives, TPDO pos+status (6 B), RPDO torque+control (4 B): 1091 / 1315 bits.
  auto one = computeBusLoad(sixDrives(1, false), 1000.0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0].cycle_time_unstuffed_s, 1091e-6, 1e-12);
  EXPECT_NEAR(one[0].cycle_time_worst_s, 1315e-6, 1e-12);
  EXPECT_EQ(percent(one[0].load_unstuffed), 109);
  EXPECT_EQ(percent(one[0].load_worst), 132);
  EXPECT_EQ(one[0].frames_per_cycle, 13);
  auto two = computeBusLoad(sixDrives(2, false), 1000.0);
  ASSERT_EQ(two.size(), 2u);
  for (const auto& l : two) {
    EXPECT_EQ(percent(l.load_unstuffed), 57);
    EXPECT_EQ(percent(l.load_worst), 69);  // 68.5 %
  }
  auto pos = computeBusLoad(sixDrives(1, true), 1000.0);
  EXPECT_EQ(percent(pos[0].load_unstuffed), 90);
  EXPECT_EQ(percent(pos[0].load_worst), 108);  // 107.5 %
  // 4 kHz does not fit even with one drive per bus.
  CanopenMapping single = sixDrives(6, false);
  for (const auto& l : computeBusLoad(single, 4000.0))
    EXPECT_GT(l.load_worst, 1.0);
}

TEST(CanBusLoad, CanFdFrameTimesAndTheReferenceMappingFit) {
  // 6-byte FD frame at 1/5 Mbit/s: 30 nominal bits + (5 + 48 + 4 + 17) data bits.
  const FrameTime t = fdFrameTime(6, 1e6, 5e6);
  EXPECT_NEAR(t.unstuffed_s, 30e-6 + 74.0 / 5e6, 1e-15);
  EXPECT_NEAR(t.worst_s, 34e-6 + (74.0 + 13.0 + 6.0) / 5e6, 1e-15);
  EXPECT_GT(fdFrameTime(20, 1e6, 5e6).unstuffed_s,
            fdFrameTime(16, 1e6, 5e6).unstuffed_s + 32.0 / 5e6);
  // canopen.md: CAN FD at 1/5 Mbit/s, six drives, one bus, 1 kHz: "about 50 %".
  CanopenMapping fd = sixDrives(1, false);
  fd.buses[0].data_bitrate = 5000000;
  const auto l = computeBusLoad(fd, 1000.0);
  EXPECT_GT(l[0].load_unstuffed, 0.45);
  EXPECT_LT(l[0].load_unstuffed, 0.60);
  const CanopenMapping ref = canMappingOf(canopenModel());
  EXPECT_TRUE(checkBusLoad(ref, 1000.0).empty()) << checkBusLoad(ref, 1000.0);
  const std::string over = checkBusLoad(sixDrives(1, false), 1000.0);
  EXPECT_NE(over.find("bus 0 (can0): worst-case load 131.5 % at 1000 Hz exceeds the limit 80 %"),
            std::string::npos)
      << over;
}

std::string withCan(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json can = nlohmann::json::parse(canMappingToJson(canMappingOf(canopenModel())));
  edit(can);
  return can.dump();
}

void expectError(const std::string& text, const std::string& field, const std::string& what) {
  try {
    parseCanMapping(text, "dev.json");
    ADD_FAILURE() << "accepted; expected an error at " << field;
  } catch (const core::DeviceModelError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(CanMapping, ParsesTheReferenceAndRoundTrips) {
  const CanopenMapping m = canMappingOf(canopenModel());
  ASSERT_EQ(m.buses.size(), 2u);
  EXPECT_EQ(m.buses[0].drives.size(), 3u);
  EXPECT_EQ(m.buses[1].drives.size(), 4u);
  EXPECT_TRUE(m.buses[1].fd());
  EXPECT_EQ(m.driveCount(), 7);
  const CanopenMapping again = parseCanMapping(canMappingToJson(m), "rt");
  EXPECT_EQ(canMappingToJson(again), canMappingToJson(m));
}

TEST(CanMapping, RejectsBadContentWithFieldAndExpectation) {
  expectError(withCan([](auto& c) { c["buses"][0]["drives"][1]["node_id"] = 0; }),
              "/can/buses/0/drives/1/node_id", "expected an integer 1 to 127");
  expectError(withCan([](auto& c) { c["buses"][1]["drives"][0]["joint"] = 1; }),
              "/can/buses/1/drives/0/joint", "joint 1 is mapped twice");
  expectError(withCan([](auto& c) { c["buses"][0]["drives"].erase(2); }), "/can/buses",
              "joint 3 has none");
  expectError(withCan([](auto& c) { c["buses"][0]["drives"][0]["rated_torque"] = -1; }),
              "/can/buses/0/drives/0/rated_torque", "a positive number");
  expectError(withCan([](auto& c) {
                c["pdos"]["tpdo"][0]["objects"] = {"statusword", "target_torque"};
              }),
              "/can/pdos/tpdo/0/objects/1", "sends (TPDO)");
  expectError(withCan([](auto& c) { c["pdos"]["rpdo"][0]["transmission"] = "event"; }),
              "/can/pdos/rpdo", "target_torque in a sync RPDO");
  expectError(withCan([](auto& c) { c["heartbeat_timeout_ms"] = 5; }), "/can/heartbeat_timeout_ms",
              "more than heartbeat_producer_ms");
  expectError(withCan([](auto& c) { c["bitrate"] = 1; }), "/can/bitrate", "unknown field");
  expectError(withCan([](auto& c) { c["buses"][0]["data_bitrate"] = 500000; }),
              "/can/buses/0/data_bitrate", "at least the bitrate");
}

TEST(CanMapping, ScalesPositionAndTorque) {
  DriveMapping d;
  d.increments_per_revolution = 524288;
  d.zero_offset = 1000;
  d.rated_torque = 0.15;
  EXPECT_NEAR(d.toRadians(1000 + 131072), 3.14159265358979 / 2.0, 1e-12);
  EXPECT_EQ(d.toIncrements(3.14159265358979 / 2.0), 1000 + 131072);
  EXPECT_EQ(d.toPermille(0.15), 1000);
  EXPECT_EQ(d.toPermille(-0.075), -500);
  EXPECT_EQ(d.toPermille(1e9), 32767);
  EXPECT_EQ(d.toPermille(std::nan("")), 0);
  d.direction = -1;
  EXPECT_EQ(d.toPermille(0.15), -1000);
  EXPECT_NEAR(d.fromPermille(-1000), 0.15, 1e-15);
}

TEST(CanopenProtocol, StatuswordStatesFollowTheMaskTable) {
  // Every state's canonical word decodes back, with unrelated bits set too.
  for (DriveState s :
       {DriveState::NotReadyToSwitchOn, DriveState::SwitchOnDisabled, DriveState::ReadyToSwitchOn,
        DriveState::SwitchedOn, DriveState::OperationEnabled, DriveState::QuickStopActive,
        DriveState::FaultReactionActive, DriveState::Fault}) {
    EXPECT_EQ(decodeStatusword(statuswordFor(s)), s) << toString(s);
    EXPECT_EQ(decodeStatusword(static_cast<std::uint16_t>(statuswordFor(s) | 0xFC80u)), s)
        << toString(s);
  }
  EXPECT_EQ(decodeStatusword(0x0637), DriveState::OperationEnabled);
  EXPECT_EQ(decodeStatusword(0x0218), DriveState::Fault);
}

TEST(CanopenProtocol, DecodesFramesToTheirMeaning) {
  EXPECT_EQ(decodeFrame(makeFrame(0x603, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0})),
            "SDO write node 3 0x6060:00 = 10 (0xA, 1 bytes)");
  EXPECT_EQ(decodeFrame(makeFrame(0x583, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06})),
            "SDO abort node 3 0x6060:00 code 0x06090030 invalid value for parameter (value range "
            "exceeded)");
  EXPECT_EQ(decodeFrame(makeFrame(0x082, {0x10, 0x43, 0x08, 0, 0, 0, 0, 0})),
            "EMCY node 2 0x4310 temperature: drive excess temperature, register 0x08");
  EXPECT_EQ(decodeFrame(makeFrame(0x705, {0x05})), "heartbeat node 5 operational");
  EXPECT_EQ(decodeFrame(makeFrame(0x705, {0x00})), "boot-up node 5");
  EXPECT_EQ(decodeFrame(makeFrame(0x000, {0x01, 0x00})), "NMT start all nodes");
  EXPECT_EQ(decodeFrame(makeFrame(0x080, {})), "SYNC");
  EXPECT_EQ(decodeFrame(makeFrame(0x181, {0x00, 0x00, 0x01, 0x00, 0x37, 0x02})),
            "TPDO1 node 1: position 65536 inc, statusword 0x0237 (operation enabled)");
  EXPECT_EQ(decodeFrame(makeFrame(0x201, {0x18, 0xFC, 0x0F, 0x00})),
            "RPDO1 node 1: target torque -1000 permille, controlword 0x000F (enable operation)");
  CanFrame err;
  err.flags = CanFrame::kError;
  err.id = 0x040;
  EXPECT_EQ(decodeFrame(err), "error frame: bus-off");
  EXPECT_STREQ(emcyText(0x8130), "life guard error or heartbeat error");
  EXPECT_STREQ(emcyText(0x3333), "voltage");
  EXPECT_STREQ(emcyText(0xFF01), "vendor-specific error");
  EXPECT_STREQ(sdoAbortText(0x06020000), "object does not exist in the object dictionary");
  EXPECT_STREQ(sdoAbortText(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(sdoAbortText(0x08000022),
               "data cannot be transferred or stored in the present device state");
  // The buffer is never overrun and always terminated.
  char small[8];
  EXPECT_EQ(decodeFrame(makeFrame(0x082, {0x10, 0x43}), small, sizeof(small)), 7u);
  EXPECT_EQ(std::string(small), "EMCY no");
}

TEST(CanopenProtocol, CandumpRoundTrip) {
  std::vector<TimedFrame> frames(4);
  frames[0].t = 1700000000.123456;
  frames[0].frame = makeFrame(0x181, {0xDE, 0xAD, 0xBE, 0xEF});
  frames[1].t = 1700000000.5;
  frames[1].bus = 1;
  frames[1].frame.id = 0x12345678;
  frames[1].frame.flags = CanFrame::kExtended;
  frames[2].t = 2.000001;
  frames[2].frame = makeFrame(0x281, {});
  frames[2].frame.flags = CanFrame::kFd | CanFrame::kBrs;
  frames[2].frame.len = 12;
  for (int i = 0; i < 12; ++i)
    frames[2].frame.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  frames[3].t = 3.0;
  frames[3].frame.flags = CanFrame::kError;
  frames[3].frame.id = 0x040;
  frames[3].frame.len = 8;
  const std::string text = exportCandump(frames, {"can0", "can1"});
  EXPECT_EQ(text.substr(0, text.find('\n')), "(1700000000.123456) can0 181#DEADBEEF");
  EXPECT_NE(text.find("can1 12345678#"), std::string::npos);
  EXPECT_NE(text.find("281##1000102030405060708090A0B"), std::string::npos);
  EXPECT_NE(text.find("20000040#0000000000000000"), std::string::npos);
  std::vector<std::string> names;
  const auto back = importCandump(text, names);
  ASSERT_EQ(back.size(), frames.size());
  EXPECT_EQ(names, (std::vector<std::string>{"can0", "can1"}));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_NEAR(back[i].t, frames[i].t, 1e-6);
    EXPECT_EQ(back[i].bus, frames[i].bus);
    EXPECT_EQ(back[i].frame.id, frames[i].frame.id);
    EXPECT_EQ(back[i].frame.flags, frames[i].frame.flags);
    ASSERT_EQ(back[i].frame.len, frames[i].frame.len);
    for (std::size_t k = 0; k < back[i].frame.len; ++k)
      EXPECT_EQ(back[i].frame.data[k], frames[i].frame.data[k]);
  }
  EXPECT_THROW(importCandump("(1.0) can0 1234#00\n", names), CanError);
  try {
    importCandump("(1.0) can0 123#0\n", names);
    ADD_FAILURE();
  } catch (const CanError& e) {
    EXPECT_NE(std::string(e.what()).find("line 1, column"), std::string::npos) << e.what();
  }
}

TEST(CanChannel, PairCarriesFramesAndCountsMalformedRecords) {
  auto [a, b] = makeChannelPair("t");
  CanFrame f = makeFrame(0x181, {1, 2, 3, 4, 5, 6});
  ASSERT_TRUE(a->send(f));
  CanFrame g;
  double t = 0.0;
  ASSERT_TRUE(b->waitReadable(1.0));
  ASSERT_EQ(b->receive(g, t), CanChannel::Rx::Frame);
  EXPECT_EQ(g.id, 0x181u);
  EXPECT_EQ(g.len, 6);
  EXPECT_EQ(g.data[5], 6);
  EXPECT_EQ(b->receive(g, t), CanChannel::Rx::Empty);
  // A 13-byte record and a classic frame claiming 9 bytes are malformed.
  const unsigned char junk[13] = {};
  ASSERT_EQ(::send(a->fd(), junk, sizeof(junk), 0), 13);
  unsigned char bad[16] = {0x81, 0x01, 0, 0, 9};
  ASSERT_EQ(::send(a->fd(), bad, sizeof(bad), 0), 16);
  ASSERT_TRUE(b->waitReadable(1.0));
  EXPECT_EQ(b->receive(g, t), CanChannel::Rx::Malformed);
  EXPECT_EQ(b->receive(g, t), CanChannel::Rx::Malformed);
  EXPECT_EQ(b->snapshot().malformed, 2u);
  EXPECT_EQ(b->snapshot().rx_frames, 1u);
  EXPECT_EQ(a->snapshot().tx_frames, 1u);
  // Full queue: counted, never waited on.
  int sent = 0;
  for (int i = 0; i < 100000 && a->send(f); ++i)
    ++sent;
  EXPECT_GT(sent, 0);
  EXPECT_EQ(a->snapshot().tx_dropped, 1u);
  b.reset();
  EXPECT_FALSE(a->send(f));
  CanFrame h;
  EXPECT_EQ(a->receive(h, t), CanChannel::Rx::Closed);
}

TEST(CanChannel, SocketCanOpenGivesAClearError) {
  try {
    CanChannel::open("hcnone0");
    ADD_FAILURE() << "opened a CAN interface that does not exist";
  } catch (const CanError& e) {
    const std::string msg = e.what();
    // Without kernel CAN: says so and points to unix:; with it: the interface does not exist.
    const bool no_kernel = msg.find("no SocketCAN support") != std::string::npos &&
                           msg.find("unix:PATH") != std::string::npos;
    const bool no_iface = msg.find("no such CAN interface") != std::string::npos;
    EXPECT_TRUE(no_kernel || no_iface) << msg;
  }
  EXPECT_THROW(CanChannel::open("unix:/nonexistent/dir/sock"), CanError);
  for (const auto& i : listCanInterfaces())
    EXPECT_FALSE(i.name.empty());
}

// Seeded fuzz: random frames (ids biased to CANopen services, random lengths and bytes, random
// flags) through every decoder and the candump formatter/parser; random records through the
// master's receive path. Every frame decodes to a terminated, non-empty text that fits the
// buffer; every formatted line parses back (a CanError there fails the test) to the frame as the
// format carries it, and formats again to the same line; a garbled line either parses or throws
// CanError naming its line and column, never anything else.
TEST(CanFuzz, DecodersAndCandumpNeverCrash) {
  constexpr std::uint64_t kSeed = 20261213;
  constexpr int kFrames = 1000000;
  std::mt19937_64 rng(kSeed);
  char buf[160];
  int round_trips = 0;
  for (int i = 0; i < kFrames; ++i) {
    CanFrame f;
    const std::uint64_t r = rng();
    const std::uint32_t fn = static_cast<std::uint32_t>((r >> 8) % 16) << 7;
    f.id = (r & 1) ? (fn | static_cast<std::uint32_t>((r >> 16) & 0x7F))
                   : static_cast<std::uint32_t>(r >> 24) & 0x1FFFFFFF;
    f.flags = static_cast<std::uint8_t>((r >> 40) & 0x1F);
    f.len = static_cast<std::uint8_t>((r >> 48) % 70);  // includes invalid lengths
    for (auto& byte : f.data)
      byte = static_cast<std::uint8_t>(rng());
    const std::size_t n = decodeFrame(f, buf, sizeof(buf));
    ASSERT_GT(n, 0u) << "frame " << i;
    ASSERT_LT(n, sizeof(buf)) << "frame " << i;
    ASSERT_EQ(std::strlen(buf), n) << "frame " << i;
    const FrameClass c = classifyFrame(f);
    EXPECT_LE(c.node, 127);
    if (i % 50 == 0) {
      TimedFrame tf;
      tf.frame = f;
      tf.frame.len = static_cast<std::uint8_t>(std::min<int>(f.len, f.fd() ? 64 : 8));
      if (f.fd() && !validFdLength(tf.frame.len)) tf.frame.len = 8;
      tf.t = static_cast<double>(i);
      const std::string line = formatCandump(tf, "can0");
      SCOPED_TRACE(line);
      const CandumpRecord back = parseCandumpLine(line, 1);  // throws: the test fails
      const CanFrame& g = back.frame.frame;
      EXPECT_EQ(back.interface_name, "can0");
      EXPECT_EQ(back.frame.t, tf.t);
      EXPECT_EQ(g.error(), tf.frame.error());
      EXPECT_EQ(g.fd(), tf.frame.fd());
      if (tf.frame.error()) {
        EXPECT_EQ(g.id, tf.frame.id & 0x1FFFFFFFu);
      } else {
        EXPECT_EQ(g.extended(), tf.frame.extended());
        EXPECT_EQ(g.id, tf.frame.id & (tf.frame.extended() ? 0x1FFFFFFFu : 0x7FFu));
      }
      const bool remote = !tf.frame.fd() && (tf.frame.flags & CanFrame::kRtr) != 0;
      EXPECT_EQ((g.flags & CanFrame::kRtr) != 0, remote);
      if (tf.frame.fd()) {
        EXPECT_EQ((g.flags & CanFrame::kBrs) != 0, (tf.frame.flags & CanFrame::kBrs) != 0);
      }
      if (!remote) {
        ASSERT_EQ(g.len, tf.frame.len);
        for (std::size_t k = 0; k < g.len; ++k)
          EXPECT_EQ(g.data[k], tf.frame.data[k]) << "byte " << k;
      }
      EXPECT_EQ(formatCandump(back.frame, back.interface_name), line);
      ++round_trips;
      std::string garbled = line;
      garbled[static_cast<std::size_t>(rng() % garbled.size())] = static_cast<char>(rng());
      try {
        (void)parseCandumpLine(garbled, 7);
      } catch (const CanError& e) {
        EXPECT_NE(std::string(e.what()).find("line 7, column"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_EQ(round_trips, kFrames / 50);
}

TEST(CanFuzz, MasterReceivePathSurvivesRandomRecords) {
  constexpr std::uint64_t kSeed = 99;
  std::mt19937_64 rng(kSeed);
  const core::DeviceModel model = canopenModel();
  const CanopenMapping mapping = canMappingOf(model);
  std::vector<std::pair<std::unique_ptr<CanChannel>, std::unique_ptr<CanChannel>>> pairs;
  for (std::size_t b = 0; b < mapping.buses.size(); ++b)
    pairs.push_back(makeChannelPair("f"));
  std::vector<std::unique_ptr<CanChannel>> peers;
  for (auto& p : pairs)
    peers.push_back(std::move(p.second));
  CanopenOptions o;
  o.lockstep = true;
  o.tpdo_wait_s = 0.0;
  o.boot_timeout_s = 0.0;
  o.open = [&](std::size_t b, const std::string&) { return std::move(pairs[b].first); };
  CanopenDevice dev(model, mapping, o);
  // Random records (valid and invalid sizes) queued before each configure(): set-up drains and
  // handles them (heartbeats, EMCY, TPDOs, SDO replies, error frames) before failing for want of
  // real boot-ups.
  for (int round = 0; round < 20; ++round) {
    for (auto& peer : peers) {
      for (int k = 0; k < 200; ++k) {
        unsigned char rec[80];
        for (auto& byte : rec)
          byte = static_cast<unsigned char>(rng());
        const std::size_t size = (rng() % 3 == 0) ? 16 : (rng() % 3 == 0 ? 72 : rng() % 80);
        ::send(peer->fd(), rec, size, MSG_DONTWAIT);
      }
    }
    const core::IoResult r = dev.configure();
    EXPECT_FALSE(r.ok());
    pairs.clear();
    peers.clear();
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      pairs.push_back(makeChannelPair("f"));
      peers.push_back(std::move(pairs.back().second));
    }
  }
}

}  // namespace
}  // namespace hapticon::device
