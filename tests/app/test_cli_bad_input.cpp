// SPDX-License-Identifier: MIT
// hapticon-cli against hostile input: every numeric option refuses NaN, huge values and (when
// unsigned) negatives at parse time; the helper threads' priorities stay below the engine's; a
// description nested 70 000 levels deep, a named pipe, a directory, a 2 GB file, a number beyond
// a double's range, a bad sidecar or a recording the engine cannot run end with exit 2 and one
// line naming the file or option, the place and what was expected. The deep description runs
// the built executable, so a crash shows as an exit status of -1 rather than ending the suite.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::cli {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using ::testing::HasSubstr;
const auto run = test::runCliInProcess;

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// Exit 2, nothing on stdout, one line on stderr holding every one of `parts`.
void expectRefused(const CliResult& r, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  for (const std::string& p : parts)
    EXPECT_THAT(r.err, HasSubstr(p));
}

class CliHostileInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hapticon_cli_bad_input_" + std::to_string(::getpid()) + "_" +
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
  fs::path dir_;
};

std::string referenceText() {
  std::ifstream in(core::referenceDevicePath(), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The reference description with `key` nested 70 000 levels deep at the front.
std::string deepDescription(const std::string& key) {
  std::string text = referenceText();
  const std::string deep = "{\"a\":" + std::string(70000, '[') + std::string(70000, ']') + "}";
  text.insert(text.find('{') + 1, "\"" + key + "\": " + deep + ",");
  return text;
}

std::string recording(double rate_hz, int rows) {
  std::string text;
  const auto columns = core::recordingInputColumns();
  for (std::size_t i = 0; i < columns.size(); ++i)
    text += (i ? "," : "") + columns[i];
  text += "\n";
  for (int k = 0; k < rows; ++k) {
    text += std::to_string(k / rate_hz);
    for (std::size_t i = 1; i < columns.size(); ++i)
      text += ",0.1";
    text += "\n";
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// Options

// Every numeric option of every subcommand, found by walking the parser, refuses NaN, 1e300 and
// (unsigned) -1 at parse time. A trailing unknown argument makes sure nothing runs even if a
// value were accepted; the message then would not hold "expected ..., got VALUE".
TEST(CliOptions, EveryNumericOptionChecksFinitenessAndRange) {
  std::ostringstream out, err;
  CliContext ctx(out, err);
  CLI::App app{"test"};
  configureCli(app, ctx);
  int checked = 0;
  std::function<void(CLI::App*, std::vector<std::string>)> walk =
      [&](CLI::App* sub, std::vector<std::string> path) {
        path.push_back(sub->get_name());
        for (const CLI::Option* opt : sub->get_options()) {
          const std::string type = opt->get_type_name();
          const bool is_unsigned = type.rfind("UINT", 0) == 0;
          if (!is_unsigned && type.rfind("INT", 0) != 0 && type.rfind("FLOAT", 0) != 0) continue;
          const std::string name = opt->get_name();
          std::vector<std::string> bad{"nan", "1e300", "inf"};
          if (is_unsigned) bad.push_back("-1");
          for (const std::string& value : bad) {
            SCOPED_TRACE(path.back() + " " + name + " " + value);
            std::vector<std::string> args(path.begin() + 1, path.end());
            args.insert(args.end(), {name, value, "--no-such-option-anywhere"});
            const CliResult r = run(args);
            expectRefused(r, {name + ": expected ", ", got " + value});
          }
          ++checked;
        }
        for (CLI::App* child : sub->get_subcommands({}))
          walk(child, path);
      };
  walk(&app, {});
  EXPECT_GE(checked, 80);  // the walk found the options (84 of them)
}

TEST(CliOptions, TheIssuesExamplesAreRefused) {
  expectRefused(
      run({"calibration-error", "--truth", core::referenceDevicePath(), "--drift-seconds", "nan"}),
      {"--drift-seconds: expected a positive finite number in (0, 3600], got nan"});
  expectRefused(
      run({"calibration-error", "--truth", core::referenceDevicePath(), "--drift-seconds", "1e9"}),
      {"--drift-seconds", "got 1e9"});
  expectRefused(run({"calibration-error", "--truth", core::referenceDevicePath(), "--poses", "-5"}),
                {"--poses: expected an integer in [1, 1000000], got -5"});
  expectRefused(run({"send-wrench", "--to", "json:127.0.0.1:9", "--seq", "-1"}),
                {"--seq: expected a non-negative integer", "got -1"});
  expectRefused(run({"run", "--seed", "-1"}), {"--seed: expected a non-negative integer"});
  expectRefused(run({"busload", "--limit", "nan"}), {"--limit: expected", "got nan"});
}

TEST(CliOptions, HelperPrioritiesStayBelowTheEngines) {
  for (const std::string value : {"80", "81", "99", "-1"}) {
    expectRefused(run({"run", "--stream-priority", value}),
                  {"--stream-priority: expected 0 (normal scheduling) or a SCHED_FIFO priority "
                   "from 1 to 79, below the engine's 80, got " +
                   value});
    expectRefused(run({"run", "--scene-priority", value}), {"--scene-priority: expected 0"});
  }
  // Below 80 but not below a lowered engine priority.
  expectRefused(run({"run", "--free-run", "--duration", "0.01", "--priority", "40",
                     "--stream-priority", "40"}),
                {"--stream-priority: 40 is not below the engine's --priority 40 (expected at most "
                 "39)"});
  const CliResult ok = run({"run", "--free-run", "--no-realtime", "--duration", "0.01",
                            "--stream-priority", "79", "--scene-priority", "79"});
  EXPECT_EQ(ok.code, 0) << ok.err;
}

// ---------------------------------------------------------------------------------------------
// Files

TEST_F(CliHostileInput, ADescriptionNestedSeventyThousandDeepIsRefusedByEveryCommand) {
  const std::string cal = write("deep_cal.json", deepDescription("calibration"));
  const std::string can = write("deep_can.json", deepDescription("can"));
  const std::string out = path("out.json");
  const std::vector<std::vector<std::string>> commands{
      {"--device", cal, "fk", "--q=0,0,0,0,0,0"},
      {"--device", cal, "run", "--free-run", "--no-realtime", "--duration", "0.01"},
      {"--device", cal, "calibration-check"},
      {"calibration-error", "--truth", cal},
      {"--device", cal, "as-built", "--out", out},
      {"busload", "--can-mapping", can},
      {"run", "--free-run", "--no-realtime", "--duration", "0.01", "--plant-device", cal},
      {"simulate", "--duration", "0.01", "--plant-device", cal, "--out", path("sim.csv")},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args[0] + " " + args[2]);
    const CliResult r = test::runCliExecutable(args);
    expectRefused(r, {"line 1, column ", "nested deeper than 64 levels"});
    EXPECT_TRUE(r.err.find(cal) != std::string::npos || r.err.find(can) != std::string::npos)
        << r.err;
  }
}

TEST_F(CliHostileInput, PipesDirectoriesAndHugeFilesAreRefusedWithoutReadingThem) {
  const std::string pipe = path("pipe.csv");
  ASSERT_EQ(::mkfifo(pipe.c_str(), 0600), 0);
  const std::string scene_pipe = path("pipe.json");
  ASSERT_EQ(::mkfifo(scene_pipe.c_str(), 0600), 0);
  const std::string huge = path("huge.csv");
  std::ofstream(huge).put('t');
  fs::resize_file(huge, std::uintmax_t(2) << 30);  // sparse: no disk used
  expectRefused(run({"run", "--device", "replay", "--input", pipe}),
                {"--input: " + pipe + ": a named pipe, expected a recording (CSV)"});
  expectRefused(run({"run", "--device", "replay", "--input", huge}),
                {huge + ": 2048 MiB, larger than the 1024 MiB a recording (CSV) may hold"});
  expectRefused(run({"run", "--device", "replay", "--input", dir_.string()}),
                {dir_.string() + ": a directory, expected a recording (CSV)"});
  expectRefused(run({"estimate", "--input", pipe, "--out", path("est.csv")}), {pipe, "named pipe"});
  expectRefused(run({"run", "--free-run", "--duration", "0.01", "--scene", scene_pipe}),
                {"--scene: scene: " + scene_pipe + ": a named pipe, expected a scene file (JSON)"});
  expectRefused(
      run({"run", "--free-run", "--duration", "0.01", "--scene", dir_.string()}),
      {"--scene: scene: " + dir_.string() + ": a directory, expected a scene file (JSON)"});
  const std::string preset_dir = path("preset.json");
  fs::create_directory(preset_dir);
  expectRefused(run({"run", "--free-run", "--duration", "0.01", "--preset", preset_dir}),
                {"--preset: " + preset_dir + ": a directory"});
}

TEST_F(CliHostileInput, SceneErrorsNameTheFileThePlaceOrTheOption) {
  const std::string huge = write("huge.json",
                                 "{\"format\": \"hapticon-haptic-scene\", \"version\": 1,\n"
                                 "  \"max_force\": 1e400}");
  expectRefused(
      run({"run", "--free-run", "--duration", "0.01", "--scene", huge}),
      {"--scene: scene: " + huge + ": line 2, column 16: malformed JSON: number overflow"});
  expectRefused(run({"run", "--free-run", "--duration", "0.01", "--scene", ""}),
                {"--scene: expected a scene file or elements"});
  expectRefused(run({"run", "--free-run", "--duration", "0.01", "--scene", "wall", "--scene-param",
                     "wall.point=0,0,0,"}),
                {"--scene-param: scene: wall.point", "got '0,0,0,'"});
}

TEST_F(CliHostileInput, ReplayErrorsNameTheRecordingOrItsSidecar) {
  const std::string csv = write("run.csv", recording(1000.0, 50));
  const std::string meta = csv + ".meta.json";
  const auto replay = [&] {
    return run({"run", "--device", "replay", "--input", csv, "--free-run"});
  };
  ASSERT_EQ(replay().code, 0) << replay().err;
  std::ofstream(meta) << R"({"format":1})";
  expectRefused(replay(),
                {"--input: " + meta + ": /format: expected \"hapticon-recording-meta\", got 1"});
  std::ofstream(meta)
      << R"({"format": "hapticon-recording-meta", "version": 1, "scenario": "no-such"})";
  expectRefused(replay(), {meta + ": /scenario: expected a string naming a scenario"});
  fs::remove(meta);
  fs::create_directory(meta);
  expectRefused(replay(), {meta + ": a directory, expected a recording sidecar (JSON)"});
  fs::remove(meta);

  // 10 Hz: the file is named, not --rate (which was not given).
  const std::string slow = write("slow.csv", recording(10.0, 50));
  const CliResult r = run({"run", "--device", "replay", "--input", slow, "--free-run"});
  expectRefused(r, {"--input: " + slow +
                    ": the t column's sample rate is 10 Hz (expected 100 to "
                    "4000 Hz"});
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("--rate")));

  // A byte order mark before the header is accepted, as in scene and description files.
  const std::string bom = write("bom.csv", "\xEF\xBB\xBF" + recording(1000.0, 50));
  const CliResult b = run({"run", "--device", "replay", "--input", bom, "--free-run"});
  EXPECT_EQ(b.code, 0) << b.err;
}

TEST_F(CliHostileInput, ADescriptionWithAHugeNumberNamesLineAndColumn) {
  std::string text = referenceText();
  const std::size_t at = text.find("\"forearm\"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t value = text.find(':', at) + 2;
  const std::size_t end = text.find_first_of(",\n}", value);
  text.replace(value, end - value, "1e400");
  const std::string p = write("huge.json", text);
  const std::size_t line =
      1 + static_cast<std::size_t>(
              std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(value), '\n'));
  const std::size_t column = value - text.rfind('\n', value - 1);
  expectRefused(run({"--device", p, "fk", "--q=0,0,0,0,0,0"}),
                {p + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
                 ": malformed JSON: number overflow parsing '1e400'"});
}

}  // namespace
}  // namespace hapticon::cli
