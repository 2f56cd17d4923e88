// SPDX-License-Identifier: MIT
// hapticon-cli run --scene: the push scenario's hand (3 N down) against the scene's wall
// (1500 N/m, from a scene file) on the simulated device in real time with force on. The
// recorded true handle position stays within the wall's closed-form bound f/k (a loaded machine
// may stall the scene's thread, so the bound is loose here; the tight check, in stepped mode, is
// SceneFixture.TheWallHoldsTheScriptedPush...), the report counts the scene's commands and their
// delay, and bad scene options are refused with their reason. No timing is asserted.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::uint16_t freePort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// Waits (bounded) until something has bound 127.0.0.1:port.
void waitBound(std::uint16_t port) {
  const auto bound = [port] {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    const bool in_use =
        ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 && errno == EADDRINUSE;
    ::close(fd);
    return in_use;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!bound() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(bound()) << "nothing bound 127.0.0.1:" << port;
}

// Columns of a recording by name.
std::map<std::string, std::vector<double>> readCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');)
    names.push_back(c);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::size_t i = 0;
    for (std::string c; std::getline(ls, c, ',') && i < names.size(); ++i)
      cols[names[i]].push_back(std::stod(c));
  }
  return cols;
}

TEST(CliScene, TheWallPushesTheScriptedHandBackWithinItsClosedFormBound) {
  const std::string scene = writeFile("hapticon_wall_scene.json", R"({
    "format": "hapticon-haptic-scene", "version": 1, "relative": true,
    "wall": {"point": [0, 0, 0], "normal": [1, 0, 0], "stiffness": 1500, "damping": 3}
  })");
  const std::string csv = ::testing::TempDir() + "hapticon_wall_push.csv";
  const test::CliResult r =
      run({"run", "--device", "sim", "--scenario", "push", "--rate", "1000", "--duration", "1.6",
           "--no-realtime", "--enable-force", "--scene", scene, "--record", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  EXPECT_TRUE(rep["faults"].empty()) << rep["faults"];
  EXPECT_EQ(rep["final_state"], "enabled");
  ASSERT_TRUE(rep.contains("scene")) << r.out;
  const json& s = rep["scene"];
  EXPECT_EQ(s["spec"], scene);
  EXPECT_TRUE(s["placed"].get<bool>());
  EXPECT_TRUE(s["scene"]["wall"]["enabled"].get<bool>());
  EXPECT_EQ(s["scene"]["wall"]["stiffness"], 1500.0);
  EXPECT_GT(s["posted"].get<int>(), 500);
  EXPECT_GT(s["contact_cycles"]["wall"].get<int>(), 500);
  EXPECT_EQ(s["skipped"]["force_off"], 0);
  EXPECT_EQ(s["refused"], 0);
  int delays = 0;
  for (const auto& [k, v] : s["delay_cycles"].items())
    delays += v.get<int>();
  EXPECT_EQ(delays, s["latency_us"]["count"].get<int>());
  EXPECT_GT(delays, 0);
  EXPECT_EQ(s["origin"], s["scene"]["wall"]["point"]);  // relative: at the first position

  // The true handle point against the wall plane x = x_w (normal +x): f/k = 3/1500 = 2 mm.
  // Without the wall the hand pushes joint 1 from 0.35 rad to 0.64 rad in the same time (tens
  // of millimetres), so the bounds below tell the two apart by an order of magnitude.
  const double x_wall = s["scene"]["wall"]["point"][0].get<double>();
  const auto cols = readCsv(csv);
  ASSERT_EQ(cols.at("t").size(), 1600u);
  const core::DeviceModel m = core::referenceDevice();
  double peak = 0.0, held = 0.0;
  int n_held = 0;
  const std::array<const char*, 6> joints{"q1", "q2", "q3", "q4", "q5", "q6"};  // true q
  for (std::size_t i = 0; i < cols.at("t").size(); ++i) {
    core::Vec6 q;
    for (int j = 0; j < 6; ++j)
      q(j) = cols.at(joints[static_cast<std::size_t>(j)])[i];
    core::HandlePose pose;
    ASSERT_EQ(core::handleForward(m, q, pose), core::KinStatus::Ok);
    const double d = x_wall - pose.position.x();
    peak = std::max(peak, d);
    const double t = cols.at("t")[i];
    if (t >= 1.0 && t < 1.5) {
      held += d;
      ++n_held;
    }
  }
  held /= n_held;
  EXPECT_LT(peak, 3.0 * 0.002);
  EXPECT_GT(held, 0.75 * 0.002);
  EXPECT_LT(held, 1.25 * 0.002);
  EXPECT_GT(s["peak_penetration_m"]["wall"].get<double>(), 0.5 * 0.002);
}

// --scene with --command: one arbiter of the run between the scene and the command port. Each
// command the port accepted was either passed to the engine or refused while the other source
// held the slot, and the report lists both sources.
TEST(CliScene, WithTheCommandPortOneArbiterServesOneSourceAtATime) {
  const std::uint16_t q = freePort();
  const std::string spec = "json:127.0.0.1:" + std::to_string(q);
  test::CliResult r;
  std::thread t([&] {
    r = run({"run", "--device", "sim", "--rate", "1000", "--duration", "0.8", "--no-realtime",
             "--enable-force", "--scene", "spring", "--command", spec});
  });
  waitBound(q);
  const test::CliResult s = run(
      {"send-wrench", "--to", spec, "--force", "0.5,0,0", "--rate", "200", "--duration", "0.2"});
  t.join();
  ASSERT_EQ(s.code, 0) << s.err;
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  EXPECT_EQ(rep["command"]["accepted"], 40);
  const json& sources = rep["scene"]["sources"];
  ASSERT_EQ(sources.size(), 2u) << sources;
  const json& udp = sources[0]["name"] == "scene" ? sources[1] : sources[0];
  const json& scene = sources[0]["name"] == "scene" ? sources[0] : sources[1];
  EXPECT_EQ(udp["name"], "udp " + spec);
  EXPECT_EQ(udp["posted"].get<int>() + udp["refused"].get<int>(), 40);
  // The runner's count is of the commands it handed to the arbiter: passed on or refused.
  EXPECT_EQ(scene["posted"].get<int>() + scene["refused"].get<int>(),
            rep["scene"]["posted"].get<int>());
  EXPECT_GT(scene["posted"].get<int>(), 0);
  EXPECT_EQ(scene["refused"], rep["scene"]["refused"]);
}

TEST(CliScene, BadSceneOptionsAreRefusedWithTheirReason) {
  const auto refused = [](const std::vector<std::string>& args, const std::string& expected) {
    std::vector<std::string> a{"run", "--device", "sim", "--duration", "0.01"};
    a.insert(a.end(), args.begin(), args.end());
    const test::CliResult r = run(a);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
  };
  refused({"--scene", "cube"},
          "--scene: 'cube' is neither a scene file (FILE.json) nor an element (expected wall, "
          "sphere, spring, comma-separated)");
  refused({"--scene", "wall", "--scene-param", "wall.stiffness=1e6"},
          "--scene: scene: wall.stiffness: expected a number from 0 to 6666.67 [N/m], got 1e+06");
  refused({"--scene", "wall", "--rate", "4000", "--scene-param", "wall.stiffness=3e4"},
          "expected a number from 0 to 26666.7 [N/m], got 30000");
  refused({"--scene", "wall", "--scene-param", "wall.stiffness"},
          "--scene-param: expected KEY=VALUE, got 'wall.stiffness'");
  refused({"--scene-param", "wall.stiffness=100"}, "--scene-param: needs --scene");
  refused({"--scene", writeFile("hapticon_bad_scene.json",
                                R"({"format": "hapticon-haptic-scene", "version": 1,
                                    "sphere": {"radius": -1}})")},
          "/sphere/radius: expected a number from 0.001 to 0.2 [m], got -1");
  refused({"--scene", ::testing::TempDir() + "no_such_scene.json"}, "cannot open file");
}

}  // namespace
}  // namespace hapticon::cli
