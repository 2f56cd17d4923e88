// SPDX-License-Identifier: MIT
#include <iostream>

#include "cli_app.hpp"

int main(int argc, char** argv) {
  return hapticon::cli::runCli(argc, argv, std::cout, std::cerr);
}
