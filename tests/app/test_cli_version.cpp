// SPDX-License-Identifier: MIT
// hapticon-cli --version: the project version from CMake and the commit the build was made from,
// in process and through the real executable.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"

namespace hapticon::cli {
namespace {

using ::testing::MatchesRegex;

// "hapticon-cli 1.2.3 (commit 0123abc)", "(commit 0123abc-dirty)" or "(commit unknown)".
// HAPTICON_TEST_PROJECT_VERSION is CMake's PROJECT_VERSION, passed independently of the
// generated header.
const std::string kExpected = std::string("hapticon-cli ") + HAPTICON_TEST_PROJECT_VERSION +
                              " \\(commit ([0-9a-f]{7,40}(-dirty)?|unknown)\\)\n";

TEST(CliVersion, PrintsTheProjectVersionAndTheCommit) {
  for (const std::vector<const char*>& argv :
       {std::vector<const char*>{"hapticon-cli", "--version"},
        std::vector<const char*>{"hapticon-cli", "fk", "--version"}}) {
    std::ostringstream out;
    std::ostringstream err;
    EXPECT_EQ(runCli(static_cast<int>(argv.size()), argv.data(), out, err), 0);
    EXPECT_THAT(out.str(), MatchesRegex(kExpected));
    EXPECT_EQ(err.str(), "");
  }
}

TEST(CliVersion, RealExecutable) {
  FILE* pipe = ::popen("'" HAPTICON_TEST_BINARY_DIR "/app/hapticon-cli' --version", "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[256];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0)
    out.append(buf, n);
  const int raw = ::pclose(pipe);
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << raw;
  EXPECT_THAT(out, MatchesRegex(kExpected));
}

}  // namespace
}  // namespace hapticon::cli
