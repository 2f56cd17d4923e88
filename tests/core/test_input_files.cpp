// SPDX-License-Identifier: MIT
// The shared readers of user input (core/util/input_file.hpp, core/util/json_input.hpp) and
// every file reader that uses them: what is not a regular file of sane size is refused before
// it is read (a named pipe without blocking, a directory, a 2 GB sparse file), and JSON nested
// too deeply, with a key twice, a number beyond a double's range or anything after its value is
// refused with the place (line and column, or the JSON pointer) and what was expected.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/recording/recording_meta.hpp"
#include "hapticon/core/util/input_file.hpp"
#include "hapticon/core/util/json_input.hpp"

namespace hc = hapticon::core;
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Kind = hc::JsonInputError::Kind;

namespace {

// A scratch directory of this test, removed at the end.
class InputFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hapticon_input_files_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }
  // A named pipe nobody writes to: opening it for reading blocks unless the reader refuses it.
  std::string fifo(const std::string& name) const {
    EXPECT_EQ(::mkfifo(path(name).c_str(), 0600), 0);
    return path(name);
  }
  // A sparse file of `bytes` (no disk used): what a 2 GB file looks like to a reader.
  std::string sparse(const std::string& name, std::uintmax_t bytes) const {
    std::ofstream(path(name)).put('{');
    fs::resize_file(path(name), bytes);
    return path(name);
  }

  fs::path dir_;
};

std::string deep(int levels) {
  return std::string(static_cast<std::size_t>(levels), '[') +
         std::string(static_cast<std::size_t>(levels), ']');
}

hc::JsonInputError parseError(std::string_view text) {
  try {
    (void)hc::parseJsonInput(text);
  } catch (const hc::JsonInputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << text.substr(0, 80);
  return hc::JsonInputError(Kind::kMalformed, "", "");
}

template <typename Error, typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string referenceText() {
  std::ifstream in(hc::referenceDevicePath(), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The reference description with a section nested `levels` deep.
std::string descriptionWith(const std::string& key, int levels) {
  std::string text = referenceText();
  const std::size_t brace = text.find('{');
  // {"a":[[...]]}: the section is an object, as a real one is.
  const std::string inner = "{\"a\":" + deep(levels - 1) + "}";
  text.insert(brace + 1, "\"" + key + "\": " + inner + ",");
  return text;
}

std::string recordingText(double rate_hz, int rows) {
  std::string text;
  const auto columns = hc::recordingInputColumns();
  for (std::size_t i = 0; i < columns.size(); ++i)
    text += (i ? "," : "") + columns[i];
  text += "\n";
  for (int k = 0; k < rows; ++k) {
    text += std::to_string(k / rate_hz);
    for (std::size_t i = 1; i < columns.size(); ++i)
      text += ",0.125";
    text += "\n";
  }
  return text;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The file checks

TEST_F(InputFiles, MissingDirectoryPipeAndOversizedFilesAreRefusedByName) {
  EXPECT_EQ(errorOf<hc::InputFileError>([&] { hc::readInputFile(path("none"), 100, "a test"); }),
            path("none") + ": cannot open file: No such file or directory; expected a test");
  EXPECT_EQ(errorOf<hc::InputFileError>([&] { hc::readInputFile(dir_.string(), 100, "a test"); }),
            dir_.string() + ": a directory, expected a test (a regular file)");
  const std::string pipe = fifo("pipe");
  EXPECT_EQ(errorOf<hc::InputFileError>([&] { hc::readInputFile(pipe, 100, "a test"); }),
            pipe + ": a named pipe, expected a test (a regular file)");
  const std::string big = write("big", std::string(101, 'x'));
  EXPECT_EQ(errorOf<hc::InputFileError>([&] { hc::readInputFile(big, 100, "a test"); }),
            big + ": 101 bytes, larger than the 100 bytes a test may hold");
  EXPECT_EQ(hc::readInputFile(write("ok", std::string(100, 'y')), 100, "a test"),
            std::string(100, 'y'));
  EXPECT_THAT(errorOf<hc::InputFileError>([&] { hc::readInputFile("", 100, "a test"); }),
              HasSubstr("an empty path"));
}

TEST_F(InputFiles, EveryFileReaderRefusesAPipeADirectoryAndATwoGigabyteFile) {
  const std::string pipe = fifo("pipe.json");
  const std::string huge = sparse("huge.json", std::uintmax_t(2) << 30);
  const hc::SceneLimits limits = hc::sceneLimits(1000.0);
  for (const std::string& p : {pipe, huge, dir_.string()}) {
    SCOPED_TRACE(p);
    EXPECT_THAT(errorOf<hc::DeviceModelError>([&] { hc::loadDeviceModel(p); }), StartsWith(p));
    EXPECT_THAT(errorOf<hc::SceneError>([&] { hc::loadHapticScene(p, limits); }),
                StartsWith("scene: " + p));
    EXPECT_THAT(errorOf<hc::RecordingCsvError>([&] { hc::Recording::read(p); }), StartsWith(p));
    EXPECT_THAT(errorOf<hc::PresetError>([&] { hc::loadPreset(p); }), StartsWith(p));
  }
  EXPECT_THAT(errorOf<hc::SceneError>([&] { hc::loadHapticScene(huge, limits); }),
              HasSubstr("2048 MiB, larger than the 1 MiB a scene file (JSON) may hold"));
  EXPECT_THAT(errorOf<hc::RecordingCsvError>([&] { hc::Recording::read(huge); }),
              HasSubstr("2048 MiB, larger than the 1024 MiB a recording (CSV) may hold"));
  EXPECT_THAT(errorOf<hc::RecordingCsvError>([&] { hc::Recording::read(dir_.string()); }),
              HasSubstr("a directory, expected a recording (CSV)"));
}

// ---------------------------------------------------------------------------------------------
// The JSON parse

TEST(JsonInput, DepthIsBoundedBeforeTheDocumentIsBuiltWithThePlace) {
  EXPECT_NO_THROW((void)hc::parseJsonInput(deep(hc::kMaxJsonDepth)));
  const hc::JsonInputError one_more = parseError(deep(hc::kMaxJsonDepth + 1));
  EXPECT_EQ(one_more.kind(), Kind::kTooDeep);
  // The bracket that opens level 65 is byte 65 of the line.
  EXPECT_EQ(one_more.where(), "line 1, column 65");
  EXPECT_EQ(one_more.message(), "nested deeper than 64 levels; expected at most that many");
  const hc::JsonInputError e = parseError("{\n \"a\": " + deep(70000) + "}");
  EXPECT_EQ(e.kind(), Kind::kTooDeep);
  // Level 1 is the object; the array at column 7 is level 2, so the 64th '[' opens level 65.
  EXPECT_EQ(e.where(), "line 2, column " + std::to_string(7 + 63));
  // Brackets inside strings do not count.
  EXPECT_NO_THROW((void)hc::parseJsonInput("[\"" + std::string(100, '[') + "\"]"));
}

TEST(JsonInput, DuplicateKeysAreRefusedWithTheirPointer) {
  const hc::JsonInputError e = parseError(R"({"a": [1, {"b~/c": {"x": 1, "x": 2}}]})");
  EXPECT_EQ(e.kind(), Kind::kDuplicateKey);
  EXPECT_EQ(e.where(), "/a/1/b~0~1c/x");
  EXPECT_EQ(e.message(), "field \"x\" appears twice in the same object; expected it once");
  EXPECT_EQ(parseError(R"({"version":2,"version":1})").where(), "/version");
  EXPECT_NO_THROW((void)hc::parseJsonInput(R"({"a": {"x": 1}, "b": {"x": 1}})"));
}

TEST(JsonInput, HugeNumbersTrailingDataNulAndTruncationAreToldApart) {
  const hc::JsonInputError huge = parseError("{\n  \"x\": 1e400\n}");
  EXPECT_EQ(huge.kind(), Kind::kOutOfRange);
  EXPECT_EQ(huge.where(), "line 2, column 8");
  EXPECT_THAT(huge.message(), HasSubstr("1e400"));
  EXPECT_THAT(huge.message(), HasSubstr("expected a number within a double's range"));
  for (const std::string& tail :
       std::vector<std::string>{"x", ",", "]", "}", " {}", std::string("\0junk", 5)}) {
    SCOPED_TRACE(tail);
    const hc::JsonInputError e = parseError(R"({"a":1})" + tail);
    EXPECT_EQ(e.kind(), Kind::kTrailingData);
  }
  EXPECT_EQ(parseError(std::string("{\"a\":1}\0", 8)).where(), "line 1, column 8");
  EXPECT_EQ(parseError(std::string("{\"a\"\0:1}", 8)).kind(), Kind::kMalformed);
  for (const std::string cut : {"", "{", R"({"a":)", R"({"a":[1,2)", R"({"a":"x)", "tru"}) {
    SCOPED_TRACE(cut);
    EXPECT_EQ(parseError(cut).kind(), Kind::kTruncated);
  }
  EXPECT_EQ(parseError("nope").kind(), Kind::kMalformed);
  // A byte order mark is not content.
  EXPECT_EQ(hc::parseJsonInput("\xEF\xBB\xBF{\"a\":1}")["a"], 1);
}

// ---------------------------------------------------------------------------------------------
// The readers

TEST(DescriptionInput, NestingSeventyThousandDeepInAnySectionIsRefusedWithTheFileAndPlace) {
  for (const std::string key : {"calibration", "can", "inertia"}) {
    SCOPED_TRACE(key);
    const std::string text = descriptionWith(key, 70000);
    const std::string error =
        errorOf<hc::DeviceModelError>([&] { hc::parseDeviceModel(text, "deep.json"); });
    EXPECT_THAT(error, StartsWith("deep.json: line 1, column "));
    EXPECT_THAT(error, HasSubstr("nested deeper than 64 levels"));
  }
  // A section of ordinary depth still loads.
  EXPECT_NO_THROW(hc::parseDeviceModel(descriptionWith("calibration", 8), "ok.json"));
}

TEST(DescriptionInput, ByteOrderMarkIsAccepted) {
  EXPECT_NO_THROW(hc::parseDeviceModel("\xEF\xBB\xBF" + referenceText(), "bom.json"));
}

TEST_F(InputFiles, SceneFileNamesTheFileAndPlaceOfAHugeNumber) {
  const std::string p = write("huge.json",
                              "{\"format\": \"hapticon-haptic-scene\", \"version\": 1,\n"
                              "\"wall\": {\"stiffness\": 1e400}}");
  EXPECT_EQ(errorOf<hc::SceneError>([&] { hc::loadHapticScene(p, hc::sceneLimits(1000.0)); }),
            "scene: " + p +
                ": line 2, column 23: malformed JSON: number overflow parsing '1e400'; expected "
                "a number within a double's range");
}

TEST(SceneInput, AHugeWallNormalIsNormalisedWithoutOverflow) {
  hc::HapticScene huge;
  huge.wall.enabled = true;
  huge.wall.point = hc::Vec3::Zero();
  huge.wall.normal = hc::Vec3(1e308, 1e308, 0.0);
  huge.wall.stiffness = 1000.0;
  huge.wall.damping = 0.0;
  EXPECT_NO_THROW(hc::validate(huge, hc::sceneLimits(1000.0)));
  // 2.8 mm inside along the unit normal (1, 1, 0)/sqrt(2): K d along it.
  const hc::Vec3 n = hc::Vec3(1.0, 1.0, 0.0) / std::sqrt(2.0);
  const hc::Vec3 p = -0.0028 * n;
  const hc::Vec3 f = hc::wrench(huge, p, hc::Vec3::Zero(), nullptr).head<3>();
  EXPECT_NEAR((f - 1000.0 * 0.0028 * n).norm(), 0.0, 1e-9);
}

TEST(SceneInput, AVectorParameterWithATrailingCommaIsRefused) {
  hc::HapticScene s;
  EXPECT_THAT(errorOf<hc::SceneError>([&] { hc::setSceneParameter(s, "wall.point", "0,0,0,"); }),
              HasSubstr("expected 3 comma-separated numbers [m], got '0,0,0,'"));
  EXPECT_THROW(hc::setSceneParameter(s, "wall.point", ",0,0"), hc::SceneError);
  hc::setSceneParameter(s, "wall.point", "0.001,0,-0.002");
  EXPECT_EQ(s.wall.point, hc::Vec3(0.001, 0.0, -0.002));
}

TEST_F(InputFiles, RecordingWithAByteOrderMarkReads) {
  const std::string p = write("bom.csv", "\xEF\xBB\xBF" + recordingText(1000.0, 5));
  const hc::Recording r = hc::Recording::read(p, hc::recordingInputColumns());
  EXPECT_EQ(r.columns().front(), "t");
  EXPECT_EQ(r.rows(), 5u);
}

// The sidecar: every field checked, the pointer named.
TEST_F(InputFiles, SidecarRefusesWhatSimulateNeverWrites) {
  const std::string csv = path("run.csv");
  const std::string meta = csv + ".meta.json";
  const auto scenarioError = [&](const std::string& text) {
    std::ofstream(meta, std::ios::binary) << text;
    return errorOf<hc::RecordingMetaError>([&] { hc::recordingScenario(csv); });
  };
  EXPECT_EQ(hc::recordingScenario(csv), "");  // no sidecar: no scenario
  const std::string head = R"({"format": "hapticon-recording-meta", "version": 1, )";
  std::ofstream(meta) << head +
                             R"("scenario": "paper", "seed": 3, "rate_hz": 1000, "duration_s": 2})";
  EXPECT_EQ(hc::recordingScenario(csv), "paper");
  EXPECT_EQ(scenarioError(R"({"format":1})"),
            meta + ": /format: expected \"hapticon-recording-meta\", got 1");
  EXPECT_EQ(
      scenarioError(R"({"format": "hapticon-recording-meta", "version": 2, "scenario": "paper"})"),
      meta + ": /version: expected 1 (the only version this build reads), got 2");
  EXPECT_THAT(scenarioError(head + R"("scenario": "no-such"})"),
              StartsWith(meta + ": /scenario: expected a string naming a scenario (one of paper,"));
  EXPECT_THAT(scenarioError(head + R"("scenario": "no-such"})"), HasSubstr("got \"no-such\""));
  EXPECT_THAT(scenarioError(head + R"("scenario": "paper", "seed": -1})"),
              StartsWith(meta + ": /seed: expected a non-negative integer, got -1"));
  EXPECT_THAT(scenarioError(head + R"("scenario": "paper", "rate_hz": "fast"})"),
              StartsWith(meta + ": /rate_hz: expected a positive number [Hz]"));
  EXPECT_THAT(scenarioError(head + R"("scenario": "paper", "extra": 1})"),
              StartsWith(meta + ": /extra: unknown field; expected one of: format, version"));
  EXPECT_THAT(scenarioError(head + R"("scenario": "paper", "scenario": "noisy"})"),
              StartsWith(meta + ": /scenario: field \"scenario\" appears twice"));
  EXPECT_THAT(scenarioError("{\"format\": 1e400}"), StartsWith(meta + ": line 1, column 12: "));
  fs::remove(meta);
  fs::create_directory(meta);
  EXPECT_EQ(errorOf<hc::RecordingMetaError>([&] { hc::recordingScenario(csv); }),
            meta + ": a directory, expected a recording sidecar (JSON) (a regular file)");
}

TEST_F(InputFiles, PresetNamesTheFileAndPlace) {
  const std::string p = write("deep.json", deep(70000));
  EXPECT_EQ(errorOf<hc::PresetError>([&] { hc::loadPreset(p); }),
            p + ": line 1, column 65: nested deeper than 64 levels; expected at most that many");
  const std::string twice = write(
      "twice.json", R"({"format": "hapticon-estimator-preset", "format": "x", "version": 1})");
  EXPECT_THAT(errorOf<hc::PresetError>([&] { hc::loadPreset(twice); }),
              StartsWith(twice + ": /format: field \"format\" appears twice"));
}
