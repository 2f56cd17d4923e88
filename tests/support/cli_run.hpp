// SPDX-License-Identifier: MIT
#pragma once
// Runs hapticon-cli for the CLI tests: in this process through runCli(), or as the built
// executable (HAPTICON_TEST_BINARY_DIR/app/hapticon-cli) through the shell.

#include <string>
#include <vector>

namespace hapticon::test {

struct CliResult {
  int code = -1;  // exit status; -1 when the executable did not exit normally
  std::string out;
  std::string err;
};

// runCli() with argv = {"hapticon-cli", args...}, stdout and stderr captured.
CliResult runCliInProcess(const std::vector<std::string>& args);
// The built executable with `args` (each quoted for the shell); stderr goes through a temporary
// file.
CliResult runCliExecutable(const std::vector<std::string>& args);

}  // namespace hapticon::test
