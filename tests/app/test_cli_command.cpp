// SPDX-License-Identifier: MIT
// hapticon-cli run --command and send-wrench, and the round trip with the stand-alone example
// (examples/sphere_client): the example reads the binary state stream of a real-time run of the
// simulated device and renders a virtual sphere through the command port; the run's report
// counts the commands and their latency, and the wrench the state stream reports applied equals
// the sphere's law at the streamed position. Bad specs are refused. 127.0.0.1 only; no timing is
// asserted.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "udp_ports.hpp"
#include "command_options.hpp"
#include "stream_options.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

using test::freeUdpPort;
using test::waitUdpPortBound;

std::string shellOutput(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr)
    out += buf;
  ::pclose(p);
  return out;
}

TEST(CliCommand, SendWrenchReachesTheEngineAndTheReportCountsIt) {
  const std::uint16_t q = freeUdpPort();
  test::CliResult r;
  std::thread t([&] {
    r = run({"run", "--device", "sim", "--rate", "1000", "--duration", "0.6", "--no-realtime",
             "--enable-force", "--command", "json:127.0.0.1:" + std::to_string(q)});
  });
  waitUdpPortBound(q);
  const test::CliResult s =
      run({"send-wrench", "--to", "json:127.0.0.1:" + std::to_string(q), "--force", "0.5,0,-0.25",
           "--torque", "0,0.01,0", "--rate", "200", "--duration", "0.2"});
  t.join();
  ASSERT_EQ(s.code, 0) << s.err;
  const json sent = json::parse(s.out);
  EXPECT_EQ(sent["sent"], 40);
  EXPECT_EQ(sent["failed"], 0);
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  ASSERT_TRUE(rep.contains("command")) << r.out;
  const json& c = rep["command"];
  EXPECT_EQ(c["format"], "json");
  EXPECT_EQ(c["datagrams"], 40);
  EXPECT_EQ(c["accepted"], 40);
  EXPECT_EQ(c["dropped"]["total"], 0);
  EXPECT_EQ(c["senders"], 1);
  EXPECT_EQ(c["client"]["address"].get<std::string>().rfind("127.0.0.1:", 0), 0u);
  EXPECT_GT(c["engine"]["accepted"].get<int>(), 0);
  EXPECT_GE(c["engine"]["timeouts"].get<int>(), 1);  // the sender stopped: the last one faded
  // Through the arbiter, one source (the port), which passed every accepted command on.
  ASSERT_EQ(c["sources"].size(), 1u) << c.dump();
  EXPECT_EQ(c["sources"][0]["name"], "udp json:127.0.0.1:" + std::to_string(q));
  EXPECT_EQ(c["sources"][0]["posted"], 40);
  EXPECT_EQ(c["sources"][0]["refused"], 0);
  // The engine's status counts the same as its telemetry did.
  ASSERT_TRUE(rep.contains("external_commands")) << r.out;
  EXPECT_EQ(rep["external_commands"]["accepted"], c["engine"]["accepted"]);
  EXPECT_EQ(rep["external_commands"]["stale"], c["engine"]["stale"]);
  EXPECT_EQ(rep["external_commands"]["timeouts"], c["engine"]["timeouts"]);
  EXPECT_EQ(rep["external_commands"]["active"], false);  // faded by the end
  EXPECT_GT(c["latency_us"]["count"].get<int>(), 0);
  EXPECT_LE(c["latency_us"]["p50"].get<double>(), c["latency_us"]["max"].get<double>());
}

TEST(CliCommand, BadSpecsAreRefused) {
  test::CliResult r =
      run({"run", "--device", "sim", "--duration", "0.01", "--command", "bin:10.1.2.3:9000"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--command:"), std::string::npos) << r.err;
  r = run({"run", "--device", "sim", "--duration", "0.01", "--command", "udp:127.0.0.1:9000"});
  EXPECT_EQ(r.code, 2);
  r = run({"send-wrench", "--to", "bin:127.0.0.1:9", "--force", "1,2"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--force: expected three"), std::string::npos) << r.err;
  r = run({"send-wrench", "--to", "bin:192.168.0.1:9", "--force", "1,2,3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--to:"), std::string::npos) << r.err;
}

// One --allow-remote governs --stream and --command: without it both refuse a remote address
// and name the flag; with it both parse (parse only: nothing is bound or sent off the loopback).
TEST(CliCommand, OneAllowRemoteForStreamsAndCommands) {
  StreamOptions streams;
  streams.specs = {"json:192.168.7.9:9870"};
  CommandOptions command;
  command.specs = {"bin:192.168.7.9:9880"};
  try {
    parseCommandOptions(command, streams.allow_remote);
    ADD_FAILURE() << "a remote --command parsed without --allow-remote";
  } catch (const CliError& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-remote"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseStreamOptions(streams), CliError);
  streams.allow_remote = true;
  const CommandTargets at = parseCommandOptions(command, streams.allow_remote);
  ASSERT_TRUE(at.udp.has_value());
  EXPECT_FALSE(at.udp->loopback);
  const std::vector<stream::Endpoint> to = parseStreamOptions(streams);
  ASSERT_EQ(to.size(), 1u);
  EXPECT_FALSE(to[0].loopback);
}

TEST(CliCommand, SphereClientRoundTrip) {
  const std::uint16_t p = freeUdpPort();
  std::uint16_t q = freeUdpPort();
  while (q == p)
    q = freeUdpPort();
  const std::string log = ::testing::TempDir() + "hapticon_sphere_client.csv";
  const double radius = 0.05, stiffness = 300.0;
  std::string client_out;
  std::thread client([&] {
    client_out = shellOutput(std::string(HAPTICON_SPHERE_CLIENT) + " --state-port " +
                             std::to_string(p) + " --command-port " + std::to_string(q) +
                             " --relative --center 0,0,0.046 --radius 0.05 --stiffness 300" +
                             " --duration 2.5 --log " + log);
  });
  waitUdpPortBound(p);
  const test::CliResult r =
      run({"run", "--device", "sim", "--rate", "1000", "--duration", "1.5", "--no-realtime",
           "--enable-force", "--stream", "bin:127.0.0.1:" + std::to_string(p), "--command",
           "bin:127.0.0.1:" + std::to_string(q)});
  client.join();
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  const json& c = rep["command"];
  // 1500 cycles: the counts below ask for a sustained round trip (a fifth of the cycles at
  // least), not for every cycle: the client has no real-time priority and a loaded machine
  // delays it.
  EXPECT_GT(c["accepted"].get<int>(), 300) << c.dump();
  EXPECT_EQ(c["dropped"]["malformed"], 0) << c.dump();
  EXPECT_EQ(c["dropped"]["other_sender"], 0) << c.dump();
  EXPECT_GT(c["latency_us"]["count"].get<int>(), 300) << c.dump();
  EXPECT_EQ(rep["faults"].size(), 0u) << rep["faults"].dump();
  const json cl = json::parse(client_out);
  EXPECT_GT(cl["received"].get<int>(), 300) << client_out;
  EXPECT_GT(cl["contact"].get<int>(), 100) << client_out;
  const std::vector<double> center = cl["center"].get<std::vector<double>>();

  // The applied wrench of each streamed packet against the sphere's law at its position, over
  // the last third of the run (after the handle settled against the sphere).
  std::ifstream f(log);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  struct Row {
    double x[3], applied[3];
    unsigned flags;
  };
  std::vector<Row> rows;
  while (std::getline(f, line)) {
    Row row{};
    unsigned long long seq = 0;
    double t = 0.0, sent[3];
    if (std::sscanf(line.c_str(), "%llu,%lf,%u,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &seq, &t,
                    &row.flags, &row.x[0], &row.x[1], &row.x[2], &row.applied[0], &row.applied[1],
                    &row.applied[2], &sent[0], &sent[1], &sent[2]) == 12)
      rows.push_back(row);
  }
  ASSERT_GT(rows.size(), 300u);
  std::vector<double> errors;
  double law_norm = 0.0;
  for (std::size_t i = rows.size() * 2 / 3; i < rows.size(); ++i) {
    const Row& row = rows[i];
    if ((row.flags & 0x10) == 0) continue;  // wrench applied
    const double d[3] = {row.x[0] - center[0], row.x[1] - center[1], row.x[2] - center[2]};
    const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double e = 0.0, n = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double law = dist < radius ? stiffness * (radius - dist) * d[k] / dist : 0.0;
      e += (row.applied[k] - law) * (row.applied[k] - law);
      n += law * law;
    }
    errors.push_back(std::sqrt(e));
    law_norm = std::max(law_norm, std::sqrt(n));
  }
  ASSERT_GT(errors.size(), 100u);
  std::sort(errors.begin(), errors.end());
  const double p90 = errors[errors.size() * 9 / 10];
  EXPECT_GT(law_norm, 0.05);  // in contact: the sphere pushes
  EXPECT_LT(p90, 0.02 + 0.05 * law_norm) << "p90 error " << p90 << " N, law up to " << law_norm;
}

}  // namespace
}  // namespace hapticon::cli
