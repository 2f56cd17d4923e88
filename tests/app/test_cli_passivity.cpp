// SPDX-License-Identifier: MIT
// hapticon-cli run --passivity: the command path's passivity controller on by default and off
// on request, the report's "passivity" object for both rendering paths, and a bad value refused.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

json report(const std::vector<std::string>& extra) {
  std::vector<std::string> a{"run",      "--device", "sim",          "--rate", "1000",
                             "--duration", "0.05",   "--no-realtime", "--enable-force"};
  a.insert(a.end(), extra.begin(), extra.end());
  const test::CliResult r = run(a);
  EXPECT_EQ(r.code, 0) << r.err;
  return r.code == 0 ? json::parse(r.out) : json::object();
}

TEST(CliPassivity, OnByDefaultForTheCommandPathOffOnRequestAndReportedPerPath) {
  const json on = report({});
  ASSERT_TRUE(on.contains("passivity")) << on.dump();
  for (const char* path : {"environment", "external"}) {
    const json& p = on["passivity"][path];
    for (const char* key : {"enabled", "energy_j", "min_energy_j", "dissipated_j",
                            "active_cycles", "observations"})
      EXPECT_TRUE(p.contains(key)) << path << " " << key;
  }
  EXPECT_TRUE(on["passivity"]["external"]["enabled"].get<bool>());
  EXPECT_FALSE(on["passivity"]["environment"]["enabled"].get<bool>());  // the engine's own wall
  // Nothing rendered through either path: nothing observed, nothing dissipated.
  EXPECT_EQ(on["passivity"]["external"]["observations"], 0);
  EXPECT_EQ(on["passivity"]["external"]["dissipated_j"], 0.0);

  const json off = report({"--passivity", "off"});
  EXPECT_FALSE(off["passivity"]["external"]["enabled"].get<bool>());
}

TEST(CliPassivity, ABadValueIsRefusedWithItsReason) {
  const test::CliResult r =
      run({"run", "--device", "sim", "--duration", "0.01", "--passivity", "maybe"});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find("run: --passivity: expected on or off, got 'maybe'"), std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace hapticon::cli
