// SPDX-License-Identifier: MIT
// hapticon-cli and the DDS transport. With it: run --stream dds in this process and
// stream-echo --listen dds as the built executable (two processes, the loopback configuration,
// a domain of the test's own) round trip: the echo joins the five topics into packets, none
// lost or malformed, in order, and its CSV holds the run's samples (device time = cycle / rate,
// unit quaternions); send-wrench --to dds reaches run --command dds through its CommandArbiter;
// bad DDS options are refused. Without it, every DDS spec is refused with an error that says the
// build has no DDS. Both sets of tests always exist: the ones that do not apply to this build
// report themselves as skipped, with the reason. No timing is asserted: the bounds only guard
// against a hang.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

void refused(const std::vector<std::string>& args, const std::string& text) {
  const test::CliResult r = run(args);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
}

#ifdef HAPTICON_WITH_DDS
constexpr bool kDdsBuilt = true;
#else
constexpr bool kDdsBuilt = false;
#endif
constexpr const char* kNeedsDds =
    "this hapticon-cli is built without the DDS transport (HAPTICON_WITH_DDS off: Cyclone DDS, "
    "cyclonedds-dev, was not found): the DDS round trips cannot run";
constexpr const char* kNeedsNoDds =
    "this hapticon-cli has the DDS transport: the refusal of DDS specs is for builds without it";

std::vector<double> fields(const std::string& line) {
  std::vector<double> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ','))
    out.push_back(std::stod(cell));
  return out;
}

TEST(CliDdsStream, RunStreamDdsRoundTripsToStreamEchoListenDds) {
  if (!kDdsBuilt) GTEST_SKIP() << kNeedsDds;
  const std::string csv = ::testing::TempDir() + "hapticon_dds_echo.csv";
  test::CliResult echo;
  std::thread t([&] {
    echo = test::runCliExecutable({"stream-echo", "--listen", "dds", "--dds-domain", "200",
                                   "--count", "500", "--duration", "60", "--out", csv});
  });
  const test::CliResult r = run({"run", "--device", "sim", "--rate", "1000", "--duration", "4",
                                 "--no-realtime", "--stream", "dds", "--dds-domain", "200"});
  t.join();
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  const json& d = rep["dds"];
  EXPECT_EQ(d["domain"], "dds domain 200 (loopback 127.0.0.1)");
  // Latest wins: every cycle's sample is written, or replaced by a newer one before its turn,
  // or too old at its turn; none is queued or left unaccounted.
  EXPECT_EQ(d["published"].get<int>() + d["superseded"].get<int>() + d["stale"].get<int>(), 4000)
      << d.dump();
  EXPECT_EQ(d["skipped"], 0);
  EXPECT_EQ(d["failed"], 0);
  EXPECT_EQ(d["dropped"], 0);
  EXPECT_EQ(d["topics"], json({"rt/hapticon/pose", "rt/hapticon/twist", "rt/hapticon/accel",
                               "rt/hapticon/joint_states", "rt/hapticon/state"}));

  ASSERT_EQ(echo.code, 0) << echo.err;
  const json e = json::parse(echo.out);
  EXPECT_EQ(e["received"], 500) << e.dump();
  EXPECT_EQ(e["malformed"]["total"], 0) << e.dump();
  EXPECT_EQ(e["lost"], 0) << e.dump();
  EXPECT_EQ(e["late"], 0);
  EXPECT_EQ(e["last_seq"].get<int>() - e["first_seq"].get<int>(), 499);
  ASSERT_TRUE(e["latency_us"].is_object());
  EXPECT_EQ(e["latency_us"]["count"], 500);

  // The CSV: the UDP echo's header, one row per sample, in order; device time = cycle / 1000
  // (the packet's seq is the publisher's count, cycle the engine's: equal until latest wins
  // replaces a sample, then the cycle runs ahead).
  std::ifstream f(csv);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  EXPECT_EQ(line.rfind("seq,cycle,t,t_mono,receipt_mono,latency_us,state,fault,flags,valid,q1", 0),
            0u);
  int rows = 0;
  double prev_seq = -1.0;
  double prev_cycle = -1.0;
  while (std::getline(f, line)) {
    const std::vector<double> v = fields(line);
    ASSERT_EQ(v.size(), 55u);
    if (prev_seq >= 0.0) {
      EXPECT_EQ(v[0], prev_seq + 1.0);
      EXPECT_GT(v[1], prev_cycle);
    }
    prev_seq = v[0];
    prev_cycle = v[1];
    EXPECT_GE(v[1], v[0]);                   // cycle, seq
    EXPECT_NEAR(v[2], v[1] / 1000.0, 1e-9);  // t
    EXPECT_GT(v[4], v[3]);                   // received after the encoder sample
    // quaternion qx, qy, qz, qw at columns 34..37: unit, w >= 0
    const double n = std::sqrt(v[34] * v[34] + v[35] * v[35] + v[36] * v[36] + v[37] * v[37]);
    EXPECT_NEAR(n, 1.0, 1e-12);
    EXPECT_GE(v[37], 0.0);
    ++rows;
  }
  EXPECT_EQ(rows, 500);
  std::filesystem::remove(csv);
}

TEST(CliDdsStream, SendWrenchToDdsReachesRunCommandDds) {
  if (!kDdsBuilt) GTEST_SKIP() << kNeedsDds;
  test::CliResult r;
  std::thread t([&] {
    r = run({"run", "--device", "sim", "--rate", "1000", "--duration", "4", "--no-realtime",
             "--enable-force", "--command", "dds", "--dds-domain", "201"});
  });
  const test::CliResult s =
      test::runCliExecutable({"send-wrench", "--to", "dds", "--dds-domain", "201", "--force",
                              "1,0,0", "--rate", "200", "--duration", "1"});
  t.join();
  ASSERT_EQ(s.code, 0) << s.err;
  const json sj = json::parse(s.out);
  EXPECT_EQ(sj["sent"], 200);
  EXPECT_EQ(sj["failed"], 0);
  EXPECT_EQ(sj["matched_readers"], 1) << sj.dump();
  ASSERT_EQ(r.code, 0) << r.err;
  const json c = json::parse(r.out)["command"];
  EXPECT_EQ(c["format"], "dds");
  EXPECT_EQ(c["endpoint"], "dds:201/rt/hapticon/wrench_command");
  EXPECT_GT(c["accepted"].get<int>(), 0) << c.dump();
  EXPECT_EQ(c["dropped"]["malformed"], 0);
  EXPECT_EQ(c["dropped"]["other_sender"], 0);
  EXPECT_EQ(c["senders"], 1);
  EXPECT_EQ(c["client"]["address"].get<std::string>().rfind("writer ", 0), 0u);
  ASSERT_EQ(c["sources"].size(), 1u);
  EXPECT_EQ(c["sources"][0]["name"], "dds");
  EXPECT_EQ(c["sources"][0]["posted"], c["accepted"]);
  EXPECT_GT(c["engine"]["accepted"].get<int>(), 0);
  EXPECT_GT(c["latency_us"]["count"].get<int>(), 0);
}

TEST(CliDdsStream, BadDdsOptionsAreRefused) {
  if (!kDdsBuilt) GTEST_SKIP() << kNeedsDds;
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "dds", "--dds-domain", "300"},
          "--dds-domain: expected a domain id from 0 to 232, got 300");
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "dds", "--stream", "dds"},
          "--stream: dds given 2 times, at most once");
  refused({"run", "--free-run", "--duration", "0.01", "--command", "dds", "--command", "dds"},
          "--command: dds given twice, at most once");
  refused({"run", "--free-run", "--duration", "0.01", "--command", "bin:127.0.0.1:9000",
           "--command", "json:127.0.0.1:9001"},
          "--command: a second UDP command port 'json:127.0.0.1:9001'");
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "dds", "--dds-config",
           "/nonexistent/cyclone.xml"},
          "--dds-config: dds: cannot read the configuration file '/nonexistent/cyclone.xml'");
  refused({"send-wrench", "--to", "dds", "--gripper", "0.1"},
          "--gripper: a DDS command has no gripper torque");
}

TEST(CliDdsStream, WithoutTheDdsTransportEveryDdsSpecIsRefused) {
  if (kDdsBuilt) GTEST_SKIP() << kNeedsNoDds;
  const std::string no = "dds is not available: this hapticon-cli was built without the DDS";
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "dds"}, "--stream: " + no);
  refused({"run", "--free-run", "--duration", "0.01", "--command", "dds"}, "--command: " + no);
  refused({"stream-echo", "--listen", "dds"}, "--listen: " + no);
  refused({"send-wrench", "--to", "dds"}, "--to: " + no);
}

}  // namespace
}  // namespace hapticon::cli
