// SPDX-License-Identifier: MIT
// Both decoders fed bad input, deterministically (fixed seeds): truncations, wrong versions,
// oversized datagrams, mutated valid packets and random bytes. Nothing crashes (the suite runs
// under the sanitizers with -DHAPTICON_SANITIZE=ON), every input is either accepted or counted
// by reason, and an accepted binary packet re-encodes to exactly its bytes.

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "hapticon/stream/state_packet.hpp"
#include "hapticon/stream/stream_receiver.hpp"
#include "stream_test_support.hpp"

namespace hapticon::stream {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes validBinary(std::uint32_t seed) {
  StatePacket p;
  makeStatePacket(test::sampleTelemetry(seed), seed, p);
  BinaryBuffer b;
  encodeBinary(p, b);
  return Bytes(b.begin(), b.end());
}

Bytes validJson(std::uint32_t seed) {
  StatePacket p;
  makeStatePacket(test::sampleTelemetry(seed), seed, p);
  JsonBuffer b;
  const std::size_t n = encodeJson(p, b);
  return Bytes(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
}

DecodeError binaryError(const Bytes& b) {
  StatePacket p;
  return decodeBinary(b, p).error;
}

DecodeError jsonError(const Bytes& b) {
  StatePacket p;
  return decodeJson(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()), p).error;
}

// A receiver on a free loopback port, used only through accept() (no datagram is sent).
StreamReceiver receiverFor(StreamFormat f) {
  Endpoint e = parseEndpoint("json:127.0.0.1:" + std::to_string(test::freeLoopbackPort()));
  e.format = f;
  return StreamReceiver(e);
}

TEST(StreamFuzz, BinaryTruncatedVersionedAndOversizedAreRejectedByReason) {
  const Bytes good = validBinary(1);
  ASSERT_EQ(binaryError(good), DecodeError::None);
  for (std::size_t n = 0; n < good.size(); ++n) {
    const Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(binaryError(cut), DecodeError::Truncated) << n;
  }
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_EQ(binaryError(longer), DecodeError::Oversized);
  for (int v : {0, 2, 0x100, 0xFFFF}) {
    Bytes b = good;
    b[4] = static_cast<std::uint8_t>(v & 0xFF);
    b[5] = static_cast<std::uint8_t>(v >> 8);
    EXPECT_EQ(binaryError(b), DecodeError::WrongVersion) << v;
  }
  Bytes magic = good;
  magic[3] = 'X';
  EXPECT_EQ(binaryError(magic), DecodeError::BadMagic);
  Bytes size = good;
  size[6] = 0x99;
  EXPECT_EQ(binaryError(size), DecodeError::BadSize);
  Bytes state = good;
  state[40] = 5;
  EXPECT_EQ(binaryError(state), DecodeError::BadValue);
  Bytes flags = good;
  flags[43] = 0x02;  // bit 9
  EXPECT_EQ(binaryError(flags), DecodeError::BadValue);
  Bytes reserved = good;
  reserved[47] = 1;
  EXPECT_EQ(binaryError(reserved), DecodeError::BadValue);
}

TEST(StreamFuzz, JsonTruncatedVersionedAndOversizedAreRejectedByReason) {
  const Bytes good = validJson(2);
  ASSERT_EQ(jsonError(good), DecodeError::None);
  // Every strict prefix of a JSON object is incomplete.
  for (std::size_t n = 1; n < good.size(); ++n) {
    const Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(jsonError(cut), DecodeError::Truncated) << n;
  }
  EXPECT_EQ(jsonError(Bytes{}), DecodeError::Truncated);
  Bytes big(kMaxJsonPacketSize + 1, ' ');
  EXPECT_EQ(jsonError(big), DecodeError::Oversized);

  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text(good.begin(), good.end());
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    return Bytes(text.begin(), text.end());
  };
  EXPECT_EQ(jsonError(replaced("\"version\":1", "\"version\":2")), DecodeError::WrongVersion);
  EXPECT_EQ(jsonError(replaced("\"version\":1", "\"versio\":1")), DecodeError::MissingField);
  EXPECT_EQ(jsonError(replaced("\"version\":1", "\"version\":\"1\"")), DecodeError::WrongType);
  EXPECT_EQ(jsonError(replaced("\"q\":[", "\"q\":[0,")), DecodeError::WrongLength);
  EXPECT_EQ(jsonError(replaced("\"qd\":[", "\"qd\":[\"x\",")), DecodeError::WrongLength);
  EXPECT_EQ(jsonError(replaced("\"valid\":true", "\"valid\":false")), DecodeError::BadValue);
  EXPECT_EQ(jsonError(replaced("\"valid\":true", "\"valid\":1")), DecodeError::WrongType);
  EXPECT_EQ(jsonError(replaced("\"seq\":2", "\"seq\":-2")), DecodeError::BadValue);
  EXPECT_EQ(jsonError(replaced("\"seq\":2", "\"seq\":2.5")), DecodeError::WrongType);
  EXPECT_EQ(jsonError(replaced("\"state\":3", "\"state\":9")), DecodeError::BadValue);
  // A number beyond a double's range makes the JSON library throw out_of_range, not a parse
  // error: it is refused as not JSON (as the command decoder does), never an escaped exception.
  EXPECT_EQ(jsonError(replaced("\"seq\":2", "\"seq\":1e999")), DecodeError::NotJson);
  EXPECT_EQ(jsonError(replaced("\"angle\":", "\"angel\":")), DecodeError::MissingField);
  EXPECT_EQ(jsonError(replaced("\"handle\":{", "\"handle\":[{")), DecodeError::NotJson);
  EXPECT_EQ(jsonError(Bytes{'[', '1', ']'}), DecodeError::NotJson);
  EXPECT_EQ(jsonError(Bytes{'}', '{'}), DecodeError::NotJson);
  EXPECT_EQ(jsonError(Bytes{0xFF, 0xFE, '{', '}'}), DecodeError::NotJson);
}

// Mutations of valid packets and random bytes through a receiver: every datagram is counted
// once, accepted or rejected by reason; accepted binary packets are canonical.
void fuzz(StreamFormat f, std::uint32_t seed, int rounds) {
  StreamReceiver rx = receiverFor(f);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uint64_t accepted = 0;
  for (int i = 0; i < rounds; ++i) {
    const std::uint32_t s = static_cast<std::uint32_t>(i % 16);
    Bytes b = f == StreamFormat::Binary ? validBinary(s) : validJson(s);
    switch (rng() % 5) {
      case 0: {  // flip 1-4 bytes
        const int k = 1 + int(rng() % 4);
        for (int j = 0; j < k; ++j)
          b[rng() % b.size()] = static_cast<std::uint8_t>(byte(rng));
        break;
      }
      case 1:  // cut
        b.resize(rng() % b.size());
        break;
      case 2:  // random bytes of random length
        b.resize(rng() % 1024);
        for (auto& x : b)
          x = static_cast<std::uint8_t>(byte(rng));
        break;
      case 3:  // grow
        b.resize(b.size() + 1 + rng() % (f == StreamFormat::Json ? 5000 : 64),
                 static_cast<std::uint8_t>(byte(rng)));
        break;
      default: {  // a valid preamble / opening, then random bytes
        for (std::size_t j = f == StreamFormat::Binary ? 8 : 1; j < b.size(); ++j) {
          if (rng() % 8 == 0) b[j] = static_cast<std::uint8_t>(byte(rng));
        }
        break;
      }
    }
    StatePacket p;
    const auto r = rx.accept(b, p);
    if (r == StreamReceiver::Result::Packet) {
      ++accepted;
      if (f == StreamFormat::Binary) {
        BinaryBuffer again;
        encodeBinary(p, again);
        EXPECT_EQ(Bytes(again.begin(), again.end()), b) << "round " << i;
      }
    } else {
      ASSERT_EQ(r, StreamReceiver::Result::Rejected);
      EXPECT_NE(rx.last().error, DecodeError::None);
      EXPECT_STRNE(rx.last().detail, "");
    }
  }
  const ReceiverCounts& c = rx.counts();
  EXPECT_EQ(c.datagrams, std::uint64_t(rounds));
  EXPECT_EQ(c.accepted, accepted);
  EXPECT_EQ(c.accepted + c.rejectedTotal(), c.datagrams);
  EXPECT_EQ(c.rejected[0], 0u);  // "none" is never a rejection
  // Most mutations are caught (a flipped digit of a number stays a valid packet).
  EXPECT_GT(c.rejectedTotal(), c.datagrams / 2);
}

TEST(StreamFuzz, BinaryDecoderSurvivesMutationsAndRandomBytes) {
  fuzz(StreamFormat::Binary, 11, 4000);
}

TEST(StreamFuzz, JsonDecoderSurvivesMutationsAndRandomBytes) {
  fuzz(StreamFormat::Json, 12, 2000);
}

}  // namespace
}  // namespace hapticon::stream
