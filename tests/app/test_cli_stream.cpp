// SPDX-License-Identifier: MIT
// hapticon-cli run --stream and stream-echo, in this process: an echo listens on 127.0.0.1, a
// real-time run of a few hundred cycles streams to it, and the two reports agree (every cycle
// sent and received, none lost or malformed, latency measured for each); --stream-rate
// decimates; --out writes the packets; bad endpoints and rates are refused with exit status 2.
// No timing is asserted.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.hpp"
#include "udp_ports.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

using test::freeUdpPort;
using test::waitUdpPortBound;

// stream-echo on its own thread; start() returns once it has bound its port.
struct Echo {
  std::uint16_t port = freeUdpPort();
  test::CliResult result;
  std::thread thread;

  void start(const std::string& format, std::vector<std::string> extra) {
    std::vector<std::string> args{"stream-echo", "--listen",
                                  format + ":127.0.0.1:" + std::to_string(port)};
    args.insert(args.end(), extra.begin(), extra.end());
    thread = std::thread([this, args] { result = run(args); });
    waitUdpPortBound(port, "stream-echo never");
  }
  json finish() {
    thread.join();
    EXPECT_EQ(result.code, 0) << result.err;
    return json::parse(result.out);
  }
};

TEST(CliStream, RunStreamsEveryCycleToStreamEcho) {
  const std::string csv = ::testing::TempDir() + "hapticon_stream_echo.csv";
  Echo js, bin;
  js.start("json", {"--count", "200", "--duration", "30", "--out", csv});
  bin.start("bin", {"--count", "200", "--duration", "30"});
  const test::CliResult r =
      run({"run", "--device", "sim", "--rate", "1000", "--duration", "0.2", "--no-realtime",
           "--stream", "json:127.0.0.1:" + std::to_string(js.port), "--stream",
           "bin:localhost:" + std::to_string(bin.port)});
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  ASSERT_EQ(rep["cycles"], 200);
  ASSERT_EQ(rep["streams"].size(), 2u);
  EXPECT_EQ(rep["streams"][0]["endpoint"], "json:127.0.0.1:" + std::to_string(js.port));
  EXPECT_EQ(rep["streams"][1]["endpoint"], "bin:localhost:" + std::to_string(bin.port));
  EXPECT_EQ(rep["streams"][1]["format"], "bin");
  for (const json& s : rep["streams"]) {
    EXPECT_EQ(s["sent"], 200) << s.dump();
    EXPECT_EQ(s["failed"], 0) << s.dump();
    EXPECT_EQ(s["skipped"], 0) << s.dump();
    EXPECT_EQ(s["dropped"], 0) << s.dump();
    EXPECT_TRUE(s["last_error"].is_null());
    EXPECT_EQ(s["rate_hz"], 0.0);
  }
  for (Echo* e : {&js, &bin}) {
    const json echo = e->finish();
    EXPECT_EQ(echo["received"], 200) << echo.dump();
    EXPECT_EQ(echo["datagrams"], 200);
    EXPECT_EQ(echo["malformed"]["total"], 0);
    EXPECT_EQ(echo["lost"], 0);
    EXPECT_EQ(echo["late"], 0);
    EXPECT_EQ(echo["first_seq"], 0);
    EXPECT_EQ(echo["last_seq"], 199);
    ASSERT_TRUE(echo["latency_us"].is_object()) << echo.dump();
    EXPECT_EQ(echo["latency_us"]["count"], 200);
    EXPECT_GT(echo["latency_us"]["p50"].get<double>(), 0.0);
    EXPECT_LE(echo["latency_us"]["p50"].get<double>(), echo["latency_us"]["p99"].get<double>());
    EXPECT_LE(echo["latency_us"]["p99"].get<double>(), echo["latency_us"]["max"].get<double>());
  }
  // The CSV: a header and one row per packet, seq and cycle 0..199 in order.
  std::ifstream f(csv);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  EXPECT_EQ(line.rfind("seq,cycle,t,t_mono,receipt_mono,latency_us,state,fault,flags,valid,q1", 0),
            0u);
  const auto columns = std::count(line.begin(), line.end(), ',') + 1;
  EXPECT_EQ(columns, 10 + 21 + 16 + 2 + 6);
  int rows = 0;
  while (std::getline(f, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1, columns);
    const std::string prefix = std::to_string(rows) + "," + std::to_string(rows) + ",";
    EXPECT_EQ(line.rfind(prefix, 0), 0u) << line.substr(0, 40);
    ++rows;
  }
  EXPECT_EQ(rows, 200);
  std::filesystem::remove(csv);
}

TEST(CliStream, StreamRateDecimatesByDeviceTime) {
  Echo e;
  e.start("bin", {"--count", "50", "--duration", "30"});
  const test::CliResult r =
      run({"run", "--device", "sim", "--rate", "1000", "--duration", "0.2", "--no-realtime",
           "--stream", "bin:127.0.0.1:" + std::to_string(e.port), "--stream-rate", "250"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = json::parse(r.out)["streams"][0];
  EXPECT_EQ(s["sent"], 50);
  EXPECT_EQ(s["skipped"], 150);
  EXPECT_EQ(s["rate_hz"], 250.0);
  const json echo = e.finish();
  EXPECT_EQ(echo["received"], 50);
  EXPECT_EQ(echo["lost"], 0);
  EXPECT_EQ(echo["last_seq"], 49);
}

TEST(CliStream, StreamEchoWithNothingToHearReportsZero) {
  const test::CliResult r =
      run({"stream-echo", "--listen", "json:127.0.0.1:" + std::to_string(freeUdpPort()), "--duration",
           "0.05"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["received"], 0);
  EXPECT_EQ(j["datagrams"], 0);
  EXPECT_TRUE(j["latency_us"].is_null());
  EXPECT_TRUE(j["first_seq"].is_null());
}

TEST(CliStream, BadEndpointsAndRatesAreRefused) {
  const auto refused = [](const std::vector<std::string>& args, const std::string& text) {
    const test::CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(r.out.empty());
    EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
  };
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "json:192.168.1.5:9870"},
          "--stream: stream endpoint 'json:192.168.1.5:9870': 192.168.1.5 is not a loopback");
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "udp:127.0.0.1:9870"},
          "unknown format 'udp'");
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "json:127.0.0.1:9870",
           "--stream-rate", "-5"},
          "--stream-rate: expected 0 (every cycle) or a positive rate");
  refused({"run", "--free-run", "--duration", "0.01", "--stream", "json:127.0.0.1:9870",
           "--stream-priority", "100"},
          "--stream-priority: expected 0 (normal scheduling) or a SCHED_FIFO priority from 1 to "
          "79, below the engine's 80, got 100");
  refused({"stream-echo", "--listen", "bin:10.1.2.3:9870"}, "--listen: stream endpoint");
  refused({"stream-echo", "--listen", "bin:127.0.0.1:0"}, "port '0'");
  refused({"stream-echo"}, "--listen");
  refused({"stream-echo", "--listen", "bin:127.0.0.1:9870", "--duration", "0"}, "--duration");
}

}  // namespace
}  // namespace hapticon::cli
