// SPDX-License-Identifier: MIT
#include "cli_run.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "cli_app.hpp"

namespace hapticon::test {

namespace {

std::string shellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}

}  // namespace

CliResult runCliInProcess(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"hapticon-cli"};
  for (const std::string& a : args)
    argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  CliResult r;
  r.code = cli::runCli(static_cast<int>(argv.size()), argv.data(), out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

CliResult runCliExecutable(const std::vector<std::string>& args) {
  const std::string err_path =
      ::testing::TempDir() + "hapticon_cli_" + std::to_string(::getpid()) + "_stderr.txt";
  std::string command = shellQuoted(HAPTICON_TEST_BINARY_DIR "/app/hapticon-cli");
  for (const std::string& a : args)
    command += ' ' + shellQuoted(a);
  command += " 2>" + shellQuoted(err_path);
  CliResult r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0)
    r.out.append(buf, n);
  const int raw = ::pclose(pipe);
  r.code = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream err(err_path);
  r.err.assign(std::istreambuf_iterator<char>(err), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_path);
  return r;
}

}  // namespace hapticon::test
