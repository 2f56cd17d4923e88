// SPDX-License-Identifier: MIT
// A hostile client at the command port: what a JSON parser alone lets through is refused by
// reason (a NUL byte and more after a valid command, a key twice, a t_send that is negative,
// huge or an hour ahead, a complete object followed by junk), in both decoders where it applies
// and in the receiver's counters.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hapticon/stream/command_packet.hpp"
#include "hapticon/stream/command_receiver.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {
namespace {

using Bytes = std::vector<std::uint8_t>;
constexpr std::uint32_t kLoopback = 0x7F000001;
const std::string kValid = R"({"version":1,"seq":3,"wrench":[1,2,3,0,0,0]})";

DecodeResult decodeJson(const std::string& text) {
  CommandPacket p;
  return decodeCommandJson(text, p);
}

Bytes jsonCommand(std::uint64_t seq, double t_send) {
  CommandPacket p;
  p.seq = seq;
  p.t_send = t_send;
  p.wrench = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  CommandJsonBuffer b;
  const std::size_t n = encodeCommandJson(p, b);
  return Bytes(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
}

TEST(CommandInput, AnythingAfterACompleteCommandIsTrailingDataNotTruncation) {
  ASSERT_TRUE(decodeJson(kValid).ok());
  for (const std::string& tail :
       {std::string("\0", 1), std::string("\0{\"x\":1}", 8), std::string("x"), std::string(","),
        std::string("]"), std::string(" {}")}) {
    SCOPED_TRACE(tail);
    EXPECT_EQ(decodeJson(kValid + tail).error, DecodeError::TrailingData);
  }
  // Whitespace after the object is not data.
  EXPECT_TRUE(decodeJson(kValid + " \n").ok());
  // A text that stops early is still truncated.
  EXPECT_EQ(decodeJson(kValid.substr(0, kValid.size() - 1)).error, DecodeError::Truncated);
  EXPECT_EQ(toString(DecodeError::TrailingData), "trailing_data");
}

TEST(CommandInput, AKeyWrittenTwiceIsRefused) {
  EXPECT_EQ(decodeJson(R"({"version":2,"version":1,"seq":3,"wrench":[1,2,3,0,0,0]})").error,
            DecodeError::DuplicateKey);
  EXPECT_EQ(
      decodeJson(R"({"version":1,"seq":3,"wrench":[1,2,3,0,0,0],"wrench":[9,9,9,0,0,0]})").error,
      DecodeError::DuplicateKey);
  EXPECT_EQ(toString(DecodeError::DuplicateKey), "duplicate_key");
}

TEST(CommandInput, TSendOutsideTheMonotonicClocksRangeIsABadValueInBothFormats) {
  for (const double t : {-1.0, -1e300, 1e300, kMaxCommandTSend * 1.0001}) {
    SCOPED_TRACE(t);
    CommandPacket p;
    p.seq = 1;
    p.t_send = t;
    const Bytes json = jsonCommand(1, t);
    const DecodeResult rj = decodeCommandJson(
        std::string_view(reinterpret_cast<const char*>(json.data()), json.size()), p);
    EXPECT_EQ(rj.error, DecodeError::BadValue);
    EXPECT_EQ(std::string_view(rj.detail), "t_send");
    CommandBinaryBuffer b;
    p.t_send = t;
    encodeCommandBinary(p, b);
    EXPECT_EQ(decodeCommandBinary(b, p).error, DecodeError::BadValue);
  }
  CommandPacket p;
  EXPECT_TRUE(
      decodeCommandJson(R"({"version":1,"seq":3,"t_send":0,"wrench":[1,2,3,0,0,0]})", p).ok());
  EXPECT_TRUE(
      decodeCommandJson(R"({"version":1,"seq":3,"t_send":86400.5,"wrench":[1,2,3,0,0,0]})", p)
          .ok());
}

TEST(CommandInput, ALoopbackCommandFromTheFutureIsCountedAndDropped) {
  CommandReceiver r(StreamFormat::Json, nullptr);
  const SourceAddress a{kLoopback, 40000};
  const double now = 5000.0;
  EXPECT_TRUE(r.process(jsonCommand(1, now - 0.001), a, now));
  // An hour ahead would never be stale: refused as from the future instead.
  EXPECT_FALSE(r.process(jsonCommand(2, now + 3600.0), a, now));
  EXPECT_FALSE(r.process(jsonCommand(3, now + 0.021), a, now));
  EXPECT_TRUE(r.process(jsonCommand(4, now + 0.019), a, now));   // within the tolerance
  EXPECT_FALSE(r.process(jsonCommand(5, now - 0.021), a, now));  // stale
  const Bytes trailing = [] {
    Bytes b = jsonCommand(6, 0.0);
    b.push_back(0);
    b.push_back('x');
    return b;
  }();
  EXPECT_FALSE(r.process(trailing, a, now));
  const CommandCounts c = r.status().counts;
  EXPECT_EQ(c.accepted, 2u);
  EXPECT_EQ(c.future, 2u);
  EXPECT_EQ(c.stale, 1u);
  EXPECT_EQ(c.malformed[static_cast<std::size_t>(DecodeError::TrailingData)], 1u);
  EXPECT_EQ(c.droppedTotal(), 4u);
}

}  // namespace
}  // namespace hapticon::stream
