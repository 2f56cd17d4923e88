// SPDX-License-Identifier: MIT
// Seeded fuzz of the device layer's file readers, as tests/core/test_input_fuzz.cpp does for
// core's: candump logs (importCandump) and CAN mappings (parseCanMapping), mutated by byte
// flips, truncations, insertions, deep nesting, huge numbers and byte order marks
// (tests/support/input_mutation.hpp). Each either loads or throws its documented error with a
// message naming the log's line or the mapping's file; nothing else escapes, nothing crashes,
// and a second pass with the same seed gives the same outcomes.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <typeinfo>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"
#include "input_mutation.hpp"

namespace hapticon::device {
namespace {

constexpr std::uint64_t kSeed = 20261226;
constexpr int kInputs = 1500;

struct Tally {
  int accepted = 0;
  int refused = 0;
  std::size_t digest = 0;
};

template <typename Error>
Tally fuzz(const std::string& valid, const std::string& prefix,
           const std::function<void(const std::string&)>& read) {
  test::InputMutator mutator(kSeed);
  Tally t;
  for (int i = 0; i < kInputs; ++i) {
    const std::string text = mutator.mutate(valid);
    std::string outcome = "ok";
    try {
      read(text);
      ++t.accepted;
    } catch (const Error& e) {
      ++t.refused;
      outcome = e.what();
      EXPECT_EQ(outcome.rfind(prefix, 0), 0u) << "input " << i << ": " << outcome;
      EXPECT_GT(outcome.size(), prefix.size() + 2) << "input " << i;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "input " << i << ": " << typeid(e).name() << " escaped: " << e.what();
    }
    t.digest = t.digest * 1000003u ^ std::hash<std::string>{}(outcome);
  }
  return t;
}

template <typename Error>
void fuzzReader(const std::string& valid, const std::string& prefix,
                const std::function<void(const std::string&)>& read) {
  ASSERT_NO_THROW(read(valid));
  const Tally t = fuzz<Error>(valid, prefix, read);
  EXPECT_GT(t.refused, kInputs / 4);
  EXPECT_GT(t.accepted, 0);
  EXPECT_EQ(fuzz<Error>(valid, prefix, read).digest, t.digest);
}

std::string validCandump() {
  std::vector<TimedFrame> frames;
  for (int i = 0; i < 40; ++i) {
    TimedFrame f;
    f.t = 1700000000.0 + 0.001 * i;
    f.bus = static_cast<std::uint8_t>(i % 2);
    f.frame.id = static_cast<std::uint32_t>(0x180 + i % 7);
    f.frame.len = static_cast<std::uint8_t>(i % 9);
    for (std::size_t b = 0; b < f.frame.len; ++b)
      f.frame.data[b] = static_cast<std::uint8_t>(i * 13 + static_cast<int>(b));
    if (i % 11 == 0) {
      f.frame.flags = CanFrame::kFd;
      f.frame.len = 12;
    }
    frames.push_back(f);
  }
  return canopen::exportCandump(frames, {"can0", "can1"});
}

std::string validMapping() {
  const std::filesystem::path ref = core::referenceDevicePath();
  std::ifstream in(ref.parent_path() / "reference-canopen.json", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "\"can\"";
  // The "can" object alone, as `busload --can-mapping` and the console accept it.
  const std::size_t open = text.find('{', text.find(key) + key.size());
  int depth = 0;
  std::size_t close = open;
  for (; close < text.size(); ++close) {
    if (text[close] == '{') ++depth;
    if (text[close] == '}' && --depth == 0) break;
  }
  return text.substr(open, close - open + 1);
}

}  // namespace

TEST(InputFuzz, CandumpLogs) {
  fuzzReader<CanError>(validCandump(), "candump log line ", [](const std::string& text) {
    std::vector<std::string> names{"can0", "can1"};
    (void)canopen::importCandump(text, names);
  });
}

TEST(InputFuzz, CanMappings) {
  fuzzReader<core::DeviceModelError>(validMapping(), "mapping.json: ", [](const std::string& text) {
    (void)parseCanMapping(text, "mapping.json");
  });
}

}  // namespace hapticon::device
