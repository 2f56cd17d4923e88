// SPDX-License-Identifier: MIT
// The state packet: built from a telemetry sample, its binary encoding checked byte by byte
// against a packet built here from the offsets of docs/streams.md, round trips of both
// encodings, and the JSON parsed back with nlohmann::json field by field against the sample.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticon/stream/state_packet.hpp"
#include "stream_test_support.hpp"

namespace hapticon::stream {
namespace {

using nlohmann::json;

// Little-endian writes, independent of the encoder's own.
void le(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v, std::size_t bytes) {
  for (std::size_t i = 0; i < bytes; ++i)
    b.at(at + i) = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
void leDouble(std::vector<std::uint8_t>& b, std::size_t at, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, 8);
  le(b, at, bits, 8);
}

TEST(StatePacket, TakesEveryFieldFromTheSample) {
  const core::TelemetrySample s = test::sampleTelemetry(3);
  StatePacket p;
  makeStatePacket(s, 41, p);
  EXPECT_EQ(p.seq, 41u);
  EXPECT_EQ(p.cycle, s.cycle);
  EXPECT_EQ(p.t, s.t);
  EXPECT_EQ(p.t_mono, s.t_mono);
  EXPECT_EQ(p.state, 3);  // enabled
  EXPECT_EQ(p.fault, 0);
  EXPECT_EQ(p.flags, kFlagEstimateValid | kFlagHandleValid | kFlagMeasurementUsable |
                         kFlagForceEnabled | kFlagWrenchApplied);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(p.q[std::size_t(i)], s.primary.q(i));
    EXPECT_EQ(p.qd[std::size_t(i)], s.primary.qd(i));
    EXPECT_EQ(p.qdd[std::size_t(i)], s.primary.qdd(i));
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p.position[std::size_t(i)], s.handle_position(i));
    EXPECT_EQ(p.velocity[std::size_t(i)], s.handle_twist(i));
    EXPECT_EQ(p.angular_velocity[std::size_t(i)], s.handle_twist(3 + i));
    EXPECT_EQ(p.acceleration[std::size_t(i)], s.handle_accel(i));
  }
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(p.wrench_applied[std::size_t(i)], s.env_wrench(i));
  EXPECT_EQ(p.gripper_angle, s.primary.q(6));
  EXPECT_EQ(p.gripper_rate, s.primary.qd(6));

  // The quaternion (x, y, z, w), w >= 0, rotates like the sample's matrix.
  const Eigen::Quaterniond quat(p.quaternion[3], p.quaternion[0], p.quaternion[1], p.quaternion[2]);
  EXPECT_GE(p.quaternion[3], 0.0);
  EXPECT_NEAR(quat.norm(), 1.0, 1e-15);
  EXPECT_LT((quat.toRotationMatrix() - s.handle_rotation).norm(), 1e-14);
}

TEST(StatePacket, WrenchIsZeroUnlessTheTorqueCarriedIt) {
  for (int c = 0; c < 3; ++c) {
    core::TelemetrySample s = test::sampleTelemetry(4);
    if (c == 0) s.force_enabled = false;
    if (c == 1) s.state = core::DeviceState::Fault;
    if (c == 2) s.program_active = true;
    StatePacket p;
    makeStatePacket(s, 0, p);
    EXPECT_EQ((p.flags & kFlagWrenchApplied), 0) << c;
    for (double w : p.wrench_applied)
      EXPECT_EQ(w, 0.0) << c;
  }
  core::TelemetrySample s = test::sampleTelemetry(5);
  s.primary.valid = false;
  s.handle_valid = false;
  s.deadline_missed = true;
  s.wall_contact = true;
  s.saturated_mask = 0x40;
  StatePacket p;
  makeStatePacket(s, 0, p);
  EXPECT_FALSE(p.valid());
  EXPECT_EQ(p.flags, kFlagMeasurementUsable | kFlagForceEnabled | kFlagWrenchApplied |
                         kFlagWallContact | kFlagDeadlineMissed | kFlagSaturated);
}

TEST(StatePacket, BinaryLayoutMatchesTheSpecificationByteForByte) {
  const core::TelemetrySample s = test::sampleTelemetry(6);
  StatePacket p;
  makeStatePacket(s, 0x0102030405060708ull, p);
  p.fault = 7;
  p.state = 4;

  // Built from docs/streams.md's table, with literal offsets.
  std::vector<std::uint8_t> want(408, 0xEE);
  want[0] = 'H';
  want[1] = 'P';
  want[2] = 'T';
  want[3] = 'S';
  le(want, 4, 1, 2);
  le(want, 6, 408, 2);
  le(want, 8, 0x0102030405060708ull, 8);
  le(want, 16, s.cycle, 8);
  leDouble(want, 24, s.t);
  leDouble(want, 32, s.t_mono);
  want[40] = 4;
  want[41] = 7;
  le(want, 42, p.flags, 2);
  le(want, 44, 0, 4);
  for (int i = 0; i < 7; ++i) {
    leDouble(want, 48 + 8 * std::size_t(i), s.primary.q(i));
    leDouble(want, 104 + 8 * std::size_t(i), s.primary.qd(i));
    leDouble(want, 160 + 8 * std::size_t(i), s.primary.qdd(i));
  }
  for (int i = 0; i < 3; ++i) {
    leDouble(want, 216 + 8 * std::size_t(i), s.handle_position(i));
    leDouble(want, 272 + 8 * std::size_t(i), s.handle_twist(i));
    leDouble(want, 296 + 8 * std::size_t(i), s.handle_twist(3 + i));
    leDouble(want, 320 + 8 * std::size_t(i), s.handle_accel(i));
  }
  for (int i = 0; i < 4; ++i)
    leDouble(want, 240 + 8 * std::size_t(i), p.quaternion[std::size_t(i)]);
  leDouble(want, 344, s.primary.q(6));
  leDouble(want, 352, s.primary.qd(6));
  for (int i = 0; i < 6; ++i)
    leDouble(want, 360 + 8 * std::size_t(i), s.env_wrench(i));

  BinaryBuffer got;
  got.fill(0xAA);
  encodeBinary(p, got);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
    ASSERT_EQ(int(got[i]), int(want[i])) << "byte " << i;

  StatePacket back;
  ASSERT_TRUE(decodeBinary(got, back).ok());
  EXPECT_EQ(back, p);
}

TEST(StatePacket, BinaryRoundTripKeepsEveryBitIncludingNonFinite) {
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    StatePacket p;
    makeStatePacket(test::sampleTelemetry(seed), seed * 1000003ull, p);
    if (seed == 7) {
      p.q[2] = std::numeric_limits<double>::infinity();
      p.wrench_applied[5] = -0.0;
    }
    BinaryBuffer b;
    encodeBinary(p, b);
    StatePacket back;
    ASSERT_TRUE(decodeBinary(b, back).ok()) << seed;
    BinaryBuffer again;
    encodeBinary(back, again);
    EXPECT_EQ(again, b) << seed;
    EXPECT_EQ(back, p) << seed;
  }
}

TEST(StatePacket, JsonReadsBackAsTheSampleFieldByField) {
  core::TelemetrySample s = test::sampleTelemetry(8);
  s.passivity_external.observing = true;
  s.passivity_external.enabled = true;
  s.passivity_external.active = true;
  s.passivity_external.energy = core::Vec3(1e-4, -2e-4, 3.5e-5);
  s.passivity_external.energy_total = s.passivity_external.energy.sum();
  s.passivity_external.dissipated_total = 7.25e-4;
  s.passivity_external.power = 0.0125;
  s.passivity_external.damping = core::Vec3(0.0, 12.5, 0.0);
  s.passivity_environment.observing = true;
  s.passivity_environment.energy_total = 0.0045;
  StatePacket p;
  makeStatePacket(s, 77, p);
  JsonBuffer buf;
  const std::size_t n = encodeJson(p, buf);
  const json j = json::parse(std::string(buf.data(), n));

  EXPECT_EQ(j["t"].get<double>(), s.t);
  EXPECT_EQ(j["seq"].get<std::uint64_t>(), 77u);
  EXPECT_EQ(j["state"].get<int>(), static_cast<int>(s.state));
  EXPECT_EQ(j["valid"].get<bool>(), true);
  EXPECT_EQ(j["cycle"].get<std::uint64_t>(), s.cycle);
  EXPECT_EQ(j["t_mono"].get<double>(), s.t_mono);
  EXPECT_EQ(j["fault"].get<int>(), 0);
  EXPECT_EQ(j["flags"].get<int>(), p.flags);
  EXPECT_EQ(j["version"].get<int>(), 1);
  const auto expectArray = [](const json& a, const auto& v, const char* name) {
    ASSERT_TRUE(a.is_array()) << name;
    ASSERT_EQ(a.size(), std::size_t(v.size())) << name;
    for (std::size_t i = 0; i < a.size(); ++i)
      EXPECT_EQ(a[i].get<double>(), v(Eigen::Index(i))) << name << "[" << i << "]";
  };
  expectArray(j["q"], s.primary.q, "q");
  expectArray(j["qd"], s.primary.qd, "qd");
  expectArray(j["qdd"], s.primary.qdd, "qdd");
  const json& h = j["handle"];
  expectArray(h["position"], s.handle_position, "position");
  expectArray(h["velocity"], core::Vec3(s.handle_twist.head<3>()), "velocity");
  expectArray(h["angular_velocity"], core::Vec3(s.handle_twist.tail<3>()), "angular_velocity");
  expectArray(h["acceleration"], core::Vec3(s.handle_accel.head<3>()), "acceleration");
  ASSERT_EQ(h["quaternion"].size(), 4u);
  const Eigen::Quaterniond quat(h["quaternion"][3].get<double>(), h["quaternion"][0].get<double>(),
                                h["quaternion"][1].get<double>(), h["quaternion"][2].get<double>());
  EXPECT_LT((quat.toRotationMatrix() - s.handle_rotation).norm(), 1e-14);
  EXPECT_EQ(j["gripper"]["angle"].get<double>(), s.primary.q(6));
  EXPECT_EQ(j["gripper"]["rate"].get<double>(), s.primary.qd(6));
  expectArray(j["wrench_applied"], s.env_wrench, "wrench_applied");
  const json& pe = j["passivity"]["external"];
  EXPECT_TRUE(pe["observing"].get<bool>());
  EXPECT_TRUE(pe["enabled"].get<bool>());
  EXPECT_TRUE(pe["active"].get<bool>());
  EXPECT_EQ(pe["energy"].get<double>(), s.passivity_external.energy_total);
  expectArray(pe["energy_axes"], s.passivity_external.energy, "energy_axes");
  EXPECT_EQ(pe["dissipated"].get<double>(), 7.25e-4);
  EXPECT_EQ(pe["power"].get<double>(), 0.0125);
  expectArray(pe["damping"], s.passivity_external.damping, "damping");
  EXPECT_EQ(pe.size(), 8u);
  EXPECT_EQ(j["passivity"]["environment"]["energy"].get<double>(), 0.0045);
  EXPECT_FALSE(j["passivity"]["environment"]["enabled"].get<bool>());
  EXPECT_EQ(j["passivity"].size(), 2u);
  // Nothing but the documented keys.
  EXPECT_EQ(j.size(), 16u);
  EXPECT_EQ(h.size(), 5u);
  EXPECT_EQ(j["gripper"].size(), 2u);

  StatePacket back;
  ASSERT_TRUE(decodeJson(std::string_view(buf.data(), n), back).ok());
  EXPECT_EQ(back, p);

  // A packet without "passivity" (an older sender) still decodes, with zeros there; a malformed
  // one is refused with the field.
  json older = json::parse(std::string(buf.data(), n));
  older.erase("passivity");
  StatePacket from_older;
  ASSERT_TRUE(decodeJson(older.dump(), from_older).ok());
  EXPECT_EQ(from_older.passivity_external, PassivityPacket{});
  json bad = json::parse(std::string(buf.data(), n));
  bad["passivity"]["external"]["energy_axes"] = json::array({1, 2});
  const DecodeResult r = decodeJson(bad.dump(), from_older);
  EXPECT_EQ(r.error, DecodeError::WrongLength);
  EXPECT_STREQ(r.detail, "passivity.external.energy_axes");
  bad = json::parse(std::string(buf.data(), n));
  bad["passivity"]["environment"]["active"] = 1;
  EXPECT_EQ(decodeJson(bad.dump(), from_older).error, DecodeError::WrongType);
}

TEST(StatePacket, JsonWritesNonFiniteAsNullAndTheLongestPacketFits) {
  StatePacket p;
  p.seq = std::numeric_limits<std::uint64_t>::max();
  p.cycle = std::numeric_limits<std::uint64_t>::max();
  p.flags = kKnownFlags;
  p.state = 4;
  p.fault = 255;
  // The longest shortest-form double.
  const double longest = -1.2345678901234567e-308;
  const auto fill = [&](auto& a) { a.fill(longest); };
  fill(p.q), fill(p.qd), fill(p.qdd), fill(p.position), fill(p.quaternion), fill(p.velocity);
  fill(p.angular_velocity), fill(p.acceleration), fill(p.wrench_applied);
  p.t = p.t_mono = p.gripper_angle = p.gripper_rate = longest;
  for (PassivityPacket* x : {&p.passivity_environment, &p.passivity_external}) {
    x->observing = x->enabled = x->active = true;
    x->energy = x->dissipated = x->power = longest;
    fill(x->energy_axes), fill(x->damping);
  }
  JsonBuffer buf;
  const std::size_t n = encodeJson(p, buf);
  EXPECT_LT(n, 2300u);  // docs/streams.md: at most about 2.2 kB
  std::printf("longest JSON packet: %zu bytes\n", n);
  StatePacket back;
  ASSERT_TRUE(decodeJson(std::string_view(buf.data(), n), back).ok());
  EXPECT_EQ(back, p);

  p.q[0] = std::numeric_limits<double>::quiet_NaN();
  p.t = std::numeric_limits<double>::infinity();
  const std::size_t m = encodeJson(p, buf);
  const json j = json::parse(std::string(buf.data(), m));
  EXPECT_TRUE(j["q"][0].is_null());
  EXPECT_TRUE(j["t"].is_null());
  ASSERT_TRUE(decodeJson(std::string_view(buf.data(), m), back).ok());
  EXPECT_TRUE(std::isnan(back.q[0]));
  EXPECT_TRUE(std::isnan(back.t));  // null reads back as NaN
}

}  // namespace
}  // namespace hapticon::stream
