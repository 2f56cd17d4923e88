// SPDX-License-Identifier: MIT
// Seeded fuzz of every file reader in core (descriptions, scenes, recordings, sidecars, presets),
// in the style of the CAN decoders' fuzz (tests/device/test_canopen_protocol.cpp): valid files
// mutated by byte flips, truncations, insertions, deep nesting, huge numbers, byte order marks
// (tests/support/input_mutation.hpp). Each either loads or throws its documented error with a
// message that names the file; nothing else escapes, nothing crashes (the suite also runs under
// the sanitizers), and the inputs are bounded, so nothing hangs. The outcomes are a function of
// the seed alone: a second pass over the first inputs gives the same ones.

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>
#include <typeinfo>

#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/recording/recording_meta.hpp"
#include "input_mutation.hpp"

namespace hc = hapticon::core;

namespace {

constexpr std::uint64_t kSeed = 20261225;
constexpr int kInputs = 1500;  // per reader

struct Tally {
  int accepted = 0;
  int refused = 0;
  std::size_t digest = 0;  // of every outcome, in order
  void add(const std::string& outcome) {
    digest = digest * 1000003u ^ std::hash<std::string>{}(outcome);
  }
};

// Runs `read` on `inputs` mutations of `valid`. `read` returns normally when the input loads and
// throws Error otherwise; its message must start with `origin`.
template <typename Error>
Tally fuzz(const std::string& valid, const std::string& origin, int inputs, std::uint64_t seed,
           const std::function<void(const std::string&)>& read) {
  hapticon::test::InputMutator mutator(seed);
  Tally t;
  for (int i = 0; i < inputs; ++i) {
    const std::string text = mutator.mutate(valid);
    try {
      read(text);
      ++t.accepted;
      t.add("ok");
    } catch (const Error& e) {
      ++t.refused;
      const std::string what = e.what();
      t.add(what);
      EXPECT_EQ(what.rfind(origin + ": ", 0), 0u) << "input " << i << ": " << what;
      EXPECT_GT(what.size(), origin.size() + 2) << "input " << i;
      EXPECT_EQ(what.find('\n'), std::string::npos) << "input " << i << ": " << what;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "input " << i << ": " << typeid(e).name() << " escaped: " << e.what();
    }
  }
  return t;
}

template <typename Error>
void fuzzReader(const std::string& valid, const std::string& origin,
                const std::function<void(const std::string&)>& read) {
  // The valid file itself loads: the mutations start from something the reader accepts.
  ASSERT_NO_THROW(read(valid));
  const Tally t = fuzz<Error>(valid, origin, kInputs, kSeed, read);
  EXPECT_GT(t.refused, kInputs / 2);
  EXPECT_GT(t.accepted, 0);  // a leading byte order mark, a flipped byte in a string, ...
  const Tally again = fuzz<Error>(valid, origin, kInputs, kSeed, read);
  EXPECT_EQ(again.digest, t.digest);
  EXPECT_EQ(again.accepted, t.accepted);
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string validRecording() {
  std::string text;
  const auto columns = hc::simulationCsvColumns();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) text += ',';
    text += columns[i];
  }
  text += '\n';
  for (int k = 0; k < 20; ++k) {
    text += std::to_string(k * 0.001);
    for (std::size_t i = 1; i < columns.size(); ++i) {
      text += ',';
      text += std::to_string(0.01 * static_cast<double>(i) + 0.001 * k);
    }
    text += '\n';
  }
  return text;
}

}  // namespace

TEST(InputFuzz, DeviceDescriptions) {
  fuzzReader<hc::DeviceModelError>(
      readText(hc::referenceDevicePath()), "fuzz.json",
      [](const std::string& text) { (void)hc::parseDeviceModel(text, "fuzz.json"); });
}

TEST(InputFuzz, SceneFiles) {
  hc::HapticScene s;
  s.wall.enabled = true;
  s.sphere.enabled = true;
  const hc::SceneLimits limits = hc::sceneLimits(1000.0);
  // SceneError's what() starts "scene: ".
  fuzzReader<hc::SceneError>(
      hc::hapticSceneToJson(s), "scene: scene.json",
      [&](const std::string& text) { (void)hc::parseHapticScene(text, "scene.json", limits); });
}

TEST(InputFuzz, Recordings) {
  fuzzReader<hc::RecordingCsvError>(validRecording(), "run.csv", [](const std::string& text) {
    const hc::Recording r = hc::Recording::parse(text, "run.csv", hc::recordingInputColumns());
    (void)hc::recordingRate(r);
    hc::requireFinite(r, hc::recordingInputColumns());
  });
}

TEST(InputFuzz, Presets) {
  hc::EstimatorPreset p;
  p.name = "fuzz";
  p.description = "a preset to mutate";
  p.values["ti-kf"] = {{"q_noise", 0.001}, {"adapt", 1.0}};
  p.values["levant"] = {{"L", 250.0}};
  fuzzReader<hc::PresetError>(hc::presetToJson(p), "preset.json", [](const std::string& text) {
    (void)hc::presetFromJson(text, "preset.json");
  });
}

TEST(InputFuzz, RecordingSidecars) {
  const std::string valid =
      R"({"format": "hapticon-recording-meta", "version": 1, "scenario": "paper", "seed": 3, )"
      R"("rate_hz": 1000, "duration_s": 2.5})";
  fuzzReader<hc::RecordingMetaError>(valid, "run.csv.meta.json", [](const std::string& text) {
    (void)hc::parseRecordingScenario(text, "run.csv.meta.json");
  });
}
