// SPDX-License-Identifier: MIT
#include "cli_app.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/recording/recording_meta.hpp"
#include "hapticon/version.hpp"

namespace hapticon::cli {

const core::DeviceModel& CliContext::model() {
  if (!model_) {
    model_ = std::make_unique<core::DeviceModel>(
        core::loadDeviceModel(device_path.empty() ? core::referenceDevicePath() : device_path));
  }
  return *model_;
}

namespace {

// Pretty JSON with arrays of scalars (vectors, matrix rows) kept on one line.
void writeJson(std::ostream& os, const nlohmann::json& j, int indent) {
  const auto scalarArray = [](const nlohmann::json& a) {
    for (const auto& e : a) {
      if (e.is_structured()) return false;
    }
    return true;
  };
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    os << "{\n";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      os << (first ? "" : ",\n") << pad << nlohmann::json(it.key()).dump() << ": ";
      writeJson(os, it.value(), indent + 2);
      first = false;
    }
    os << '\n' << std::string(static_cast<std::size_t>(indent), ' ') << '}';
  } else if (j.is_array() && !j.empty() && !scalarArray(j)) {
    os << "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      os << (i ? ",\n" : "") << pad;
      writeJson(os, j[i], indent + 2);
    }
    os << '\n' << std::string(static_cast<std::size_t>(indent), ' ') << ']';
  } else if (j.is_array()) {
    os << '[';
    for (std::size_t i = 0; i < j.size(); ++i)
      os << (i ? ", " : "") << j[i].dump();
    os << ']';
  } else {
    os << j.dump();
  }
}

}  // namespace

void CliContext::print(const nlohmann::json& doc) const {
  writeJson(out, doc, 0);
  out << '\n';
}

void writeCsvOrFail(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream f(path);
  if (!f) throw CliError("--out: cannot open '" + path + "' for writing");
  f.precision(10);
  write(f);
  if (!f) throw CliError("--out: writing '" + path + "' failed");
}

void writeCsvOrFail(const std::function<void()>& write) {
  try {
    write();
  } catch (const core::RecordingCsvError& e) {
    throw CliError("--out: " + std::string(e.what()));
  }
}

namespace {

std::string expectedCount(std::size_t min_count, std::size_t max_count) {
  std::string n = std::to_string(min_count);
  if (max_count > min_count + 1) n += " to " + std::to_string(max_count);
  if (max_count == min_count + 1) n += " or " + std::to_string(max_count);
  return n + " comma-separated numbers";
}

// One line on stderr, whatever the message holds.
std::string oneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

}  // namespace

std::vector<double> parseNumberList(const std::string& text, std::size_t count,
                                    const std::string& option) {
  return parseNumberList(text, count, count, option);
}

std::vector<double> parseNumberList(const std::string& text, std::size_t min_count,
                                    std::size_t max_count, const std::string& option) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string item = text.substr(start, end - start);
    while (!item.empty() && std::isspace(static_cast<unsigned char>(item.front())))
      item.erase(0, 1);
    while (!item.empty() && std::isspace(static_cast<unsigned char>(item.back())))
      item.pop_back();
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() ||
        !std::isfinite(v)) {
      throw CliError(option + ": item " + std::to_string(values.size() + 1) + " '" + item +
                     "' is not a finite number (expected " + expectedCount(min_count, max_count) +
                     ")");
    }
    values.push_back(v);
    start = end + 1;
  }
  if (values.size() < min_count || values.size() > max_count) {
    throw CliError(option + ": got " + std::to_string(values.size()) + " numbers, expected " +
                   expectedCount(min_count, max_count));
  }
  return values;
}

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CliContext ctx(out, err);
  CLI::App app{"hapticon-cli: headless Hapticon (JSON on stdout, SI units)", "hapticon-cli"};
  app.option_defaults()->always_capture_default();
  app.add_option("--device", ctx.device_path,
                 "Device description file (JSON; default: the reference device). May be given "
                 "before or after the subcommand.")
      ->type_name("FILE");
  app.footer(
      "Run 'hapticon-cli SUBCOMMAND --help' for a subcommand's options and output.\n"
      "Examples:\n"
      "  hapticon-cli fk --q=0,0,0,0,0,0\n"
      "  hapticon-cli ik --platform=0,0,0.13\n"
      "  hapticon-cli --device my_device.json dynamics --q=0.1,0.2,0.3,0,0,0 --qd=1,0,0,0,0,0\n"
      "Output: JSON on stdout, SI units (m, rad, s, kg, N*m).\n"
      "Exit status: 0 success; 2 bad input (one line on stderr, nothing on stdout); 1 internal "
      "error.");
  app.set_version_flag("--version", std::string("hapticon-cli ") + kVersionLine,
                       "Print the version and the git commit built, then exit");
  app.require_subcommand(1);
  app.fallthrough();  // global options such as --device may also follow the subcommand

  registerKinematicsCommands(app, ctx);
  registerSimulateCommands(app, ctx);
  registerEstimateCommands(app, ctx);
  registerSelfTuneCommands(app, ctx);
  registerAnalysisCommands(app, ctx);
  registerRunCommands(app, ctx);
  registerCalibrateCommands(app, ctx);
  registerCanCommands(app, ctx);
  registerStreamCommands(app, ctx);
  registerSendWrenchCommands(app, ctx);
  registerZWidthCommands(app, ctx);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    out << e.what() << '\n';
    return 0;
  } catch (const CLI::ParseError& e) {
    // An unknown word where the subcommand belongs: say so rather than "subcommand required".
    if (app.get_subcommands().empty() && !app.remaining().empty()) {
      std::string known;
      for (const CLI::App* sub : app.get_subcommands({})) {
        if (!known.empty()) known += ", ";
        known += sub->get_name();
      }
      err << "hapticon-cli: unknown command '" << app.remaining().front() << "' (expected one of "
          << known << ")\n";
      return 2;
    }
    err << "hapticon-cli: " << oneLine(e.what()) << '\n';
    return 2;
  }
  // Buffer stdout so that a failing command prints nothing there.
  std::ostringstream buffered;
  CliContext* c = &ctx;
  std::ostream* real_out = &out;
  try {
    struct Redirect {
      std::streambuf* saved;
      std::ostream& os;
      Redirect(std::ostream& o, std::streambuf* b) : saved(o.rdbuf(b)), os(o) {}
      ~Redirect() { os.rdbuf(saved); }
    } redirect(*real_out, buffered.rdbuf());
    if (c->action) c->action();
  } catch (const CliError& e) {
    err << "hapticon-cli: " << oneLine(e.what()) << '\n';
    return 2;
  } catch (const CliResultFailure& e) {
    out << buffered.str();
    err << "hapticon-cli: " << e.what() << '\n';
    return 1;
  } catch (const core::DeviceModelError& e) {
    err << "hapticon-cli: " << (ctx.device_path.empty() ? "" : "--device: ") << oneLine(e.what())
        << '\n';
    return 2;
  } catch (const std::exception& e) {
    err << "hapticon-cli: error: " << oneLine(e.what()) << '\n';
    return 1;
  }
  out << buffered.str();
  return 0;
}

core::EstimatorPreset presetOrFail(const std::string& spec, const core::DeviceModel& m,
                                   double rate) {
  const auto names = core::estimatorPresetNames();
  if (std::find(names.begin(), names.end(), spec) != names.end()) {
    return core::builtinPreset(spec, m, rate);
  }
  if (!std::filesystem::exists(spec)) {
    std::string known;
    for (const std::string& n : names)
      known += (known.empty() ? "" : ", ") + n;
    throw CliError("--preset: '" + spec + "' is neither a built-in preset (" + known +
                   ") nor an existing preset file");
  }
  try {
    return core::loadPreset(spec);
  } catch (const core::PresetError& e) {
    throw CliError(std::string("--preset: ") + e.what());
  }
}

StartingTuning startingTuning(const std::string& preset_option, const std::string& scenario,
                              const std::string& scenario_origin) {
  StartingTuning t;
  if (!preset_option.empty()) {
    t.preset = preset_option == "none" ? std::string() : preset_option;
    t.rule = "--preset " + preset_option;
    return t;
  }
  if (scenario.empty()) {
    t.rule = "default rule: no scenario known" +
             (scenario_origin.empty() ? std::string() : " (" + scenario_origin + ")") +
             ", the estimators' defaults";
    return t;
  }
  t.preset = core::tuningForScenario(scenario);
  t.rule = "tuning rule for scenario '" + scenario + "'" +
           (scenario_origin.empty() ? std::string() : " (" + scenario_origin + ")");
  return t;
}

void applyStartingTuning(core::Estimator& e, const StartingTuning& tuning,
                         const core::DeviceModel& m, double rate) {
  if (tuning.preset.empty()) return;
  applyPresetOrFail(e, presetOrFail(tuning.preset, m, rate));
}

nlohmann::json tuningJson(const StartingTuning& tuning) {
  return {{"preset", core::tuningLabel(tuning.preset)}, {"rule", tuning.rule}};
}

nlohmann::json adaptationJson(const core::Estimator& e) {
  if (!core::hasParameter(e, "adapt")) return nullptr;
  const double adapt = e.parameter("adapt");
  nlohmann::json pinned = nlohmann::json::array(), adapting = nlohmann::json::array();
  for (const core::ParameterInfo& p : e.parameters()) {
    if (!p.adaptive) continue;
    (e.pinned(p.key) ? pinned : adapting).push_back(p.key);
  }
  return {{"adapt", adapt},
          {"mode", adapt < 0.5   ? "off"
                   : adapt < 1.5 ? "prediction"
                                 : "likelihood"},
          {"pinned", pinned},
          {"adapting", adapting}};
}

std::string recordingMetaPath(const std::string& csv_path) {
  return core::recordingMetaPath(csv_path);
}

void writeRecordingMeta(const std::string& csv_path, const nlohmann::json& meta) {
  const std::string path = recordingMetaPath(csv_path);
  nlohmann::json doc = meta;
  doc["format"] = "hapticon-recording-meta";
  doc["version"] = 1;
  std::ofstream f(path);
  if (!f) throw CliError("--out: cannot open '" + path + "' for writing");
  f << doc.dump(2) << "\n";
  if (!f) throw CliError("--out: writing '" + path + "' failed");
}

std::string recordingScenario(const std::string& csv_path) {
  try {
    return core::recordingScenario(csv_path);
  } catch (const core::RecordingMetaError& e) {
    throw CliError(std::string("--input: ") + e.what());
  }
}

void applyPresetOrFail(core::Estimator& e, const core::EstimatorPreset& p) {
  try {
    core::applyPreset(e, p);
  } catch (const std::invalid_argument& ex) {
    throw CliError(std::string("--preset: ") + ex.what());
  }
}

}  // namespace hapticon::cli
