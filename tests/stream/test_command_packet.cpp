// SPDX-License-Identifier: MIT
// The wrench command packet (command_packet.hpp): both encodings round trip, the binary layout
// byte by byte, strict decoding with the reason, and a fuzz of both decoders (fixed seeds):
// nothing crashes, every input is accepted or refused by reason.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "hapticon/stream/command_packet.hpp"

namespace hapticon::stream {
namespace {

using Bytes = std::vector<std::uint8_t>;

CommandPacket sample(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  CommandPacket p;
  p.seq = rng() * 65536ull + rng();
  p.t_send = 1000.0 + u(rng);
  for (double& w : p.wrench)
    w = u(rng);
  p.gripper = u(rng) * 0.01;
  return p;
}

Bytes binary(const CommandPacket& p) {
  CommandBinaryBuffer b;
  encodeCommandBinary(p, b);
  return Bytes(b.begin(), b.end());
}

std::string json(const CommandPacket& p) {
  CommandJsonBuffer b;
  const std::size_t n = encodeCommandJson(p, b);
  return std::string(b.data(), n);
}

DecodeError jsonError(std::string_view text) {
  CommandPacket p;
  return decodeCommandJson(text, p).error;
}

DecodeError binaryError(const Bytes& b) {
  CommandPacket p;
  return decodeCommandBinary(b, p).error;
}

void expectEqual(const CommandPacket& a, const CommandPacket& b) {
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.t_send, b.t_send);
  EXPECT_EQ(a.wrench, b.wrench);
  EXPECT_EQ(a.gripper, b.gripper);
}

std::uint64_t le64(const Bytes& b, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i)
    v |= std::uint64_t{b[at + i]} << (8 * i);
  return v;
}

TEST(CommandPacket, BothEncodingsRoundTripExactly) {
  for (std::uint32_t seed = 1; seed < 50; ++seed) {
    const CommandPacket p = sample(seed);
    CommandPacket a, b;
    ASSERT_TRUE(decodeCommandBinary(binary(p), a).ok());
    expectEqual(a, p);
    const std::string text = json(p);
    ASSERT_TRUE(decodeCommandJson(text, b).ok()) << text;
    expectEqual(b, p);
  }
}

TEST(CommandPacket, BinaryLayoutIsLittleEndianAtTheDocumentedOffsets) {
  const CommandPacket p = sample(7);
  const Bytes b = binary(p);
  ASSERT_EQ(b.size(), 80u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "HPTC");
  EXPECT_EQ(b[4] | (b[5] << 8), 1);
  EXPECT_EQ(b[6] | (b[7] << 8), 80);
  EXPECT_EQ(le64(b, 8), p.seq);
  EXPECT_EQ(std::bit_cast<double>(le64(b, 16)), p.t_send);
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_EQ(std::bit_cast<double>(le64(b, 24 + 8 * i)), p.wrench[i]) << i;
  EXPECT_EQ(std::bit_cast<double>(le64(b, 72)), p.gripper);
}

TEST(CommandPacket, JsonDecodingIsStrictAndNamesTheReason) {
  CommandPacket p;
  ASSERT_TRUE(decodeCommandJson(R"({"version":1,"seq":3,"wrench":[1,2,3,0,0,0]})", p).ok());
  EXPECT_EQ(p.seq, 3u);
  EXPECT_EQ(p.t_send, 0.0);
  EXPECT_EQ(p.gripper, 0.0);
  EXPECT_EQ(p.wrench[2], 3.0);
  EXPECT_EQ(jsonError(R"({"seq":3,"wrench":[1,2,3,0,0,0]})"), DecodeError::MissingField);
  EXPECT_EQ(jsonError(R"({"version":2,"seq":3,"wrench":[1,2,3,0,0,0]})"),
            DecodeError::WrongVersion);
  EXPECT_EQ(jsonError(R"({"version":1,"wrench":[1,2,3,0,0,0]})"), DecodeError::MissingField);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":-1,"wrench":[1,2,3,0,0,0]})"), DecodeError::BadValue);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":"1","wrench":[1,2,3,0,0,0]})"), DecodeError::WrongType);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wrench":[1,2,3,0,0]})"), DecodeError::WrongLength);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wrench":[1,2,3,0,0,null]})"),
            DecodeError::WrongType);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wrench":[1e999,2,3,0,0,0]})"),
            DecodeError::NotJson);  // nlohmann refuses numbers out of range
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wrench":[1,2,3,0,0,0],"force":1})"),
            DecodeError::BadValue);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wrench":[1,2,3,0,0,0],"gripper":true})"),
            DecodeError::WrongType);
  EXPECT_EQ(jsonError(R"([1,2])"), DecodeError::NotJson);
  EXPECT_EQ(jsonError(R"({"version":1,"seq":1,"wr)"), DecodeError::Truncated);
  EXPECT_EQ(jsonError(std::string(1025, ' ')), DecodeError::Oversized);
}

TEST(CommandPacket, BinaryDecodingIsStrictAndNamesTheReason) {
  const Bytes good = binary(sample(3));
  for (std::size_t n = 0; n < good.size(); ++n)
    EXPECT_EQ(binaryError(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n))),
              DecodeError::Truncated)
        << n;
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_EQ(binaryError(longer), DecodeError::Oversized);
  Bytes b = good;
  b[0] = 'X';
  EXPECT_EQ(binaryError(b), DecodeError::BadMagic);
  b = good;
  b[4] = 2;
  EXPECT_EQ(binaryError(b), DecodeError::WrongVersion);
  b = good;
  b[6] = 81;
  EXPECT_EQ(binaryError(b), DecodeError::BadSize);
  CommandPacket nan = sample(3);
  nan.wrench[4] = std::nan("");
  EXPECT_EQ(binaryError(binary(nan)), DecodeError::BadValue);
  nan = sample(3);
  nan.t_send = INFINITY;
  EXPECT_EQ(binaryError(binary(nan)), DecodeError::BadValue);
}

TEST(CommandPacketFuzz, MutatedAndRandomInputsAreAcceptedOrRefusedByReason) {
  std::mt19937 rng(20261218);
  int accepted = 0, refused = 0;
  for (int k = 0; k < 20000; ++k) {
    const CommandPacket p = sample(static_cast<std::uint32_t>(k));
    Bytes b = (k % 2 == 0) ? binary(p) : [&] {
      const std::string t = json(p);
      return Bytes(t.begin(), t.end());
    }();
    const int mode = static_cast<int>(rng() % 4);
    if (mode == 0) {  // flip bytes
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int f = 0; f < flips; ++f)
        b[rng() % b.size()] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    } else if (mode == 1) {  // cut
      b.resize(rng() % (b.size() + 1));
    } else if (mode == 2) {  // random bytes
      b.resize(rng() % 200);
      for (auto& x : b)
        x = static_cast<std::uint8_t>(rng());
    } else {  // append junk
      const std::size_t n = 1 + rng() % 1100;
      for (std::size_t i = 0; i < n; ++i)
        b.push_back(static_cast<std::uint8_t>(rng()));
    }
    CommandPacket out;
    const DecodeResult rb = decodeCommandBinary(b, out);
    const DecodeResult rj =
        decodeCommandJson(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()), out);
    for (const DecodeResult& r : {rb, rj}) {
      if (r.ok()) {
        ++accepted;
        EXPECT_TRUE(std::isfinite(out.t_send) && std::isfinite(out.gripper));
      } else {
        ++refused;
        EXPECT_NE(std::string_view(r.detail), "");
      }
    }
  }
  EXPECT_GT(refused, 20000);
  EXPECT_GT(accepted, 0);  // some flips land on values and stay valid
}

}  // namespace
}  // namespace hapticon::stream
