// SPDX-License-Identifier: MIT
#include "option_checks.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>

namespace hapticon::cli {

namespace {

// 15 significant digits: 1e9 stays "1e+09", 0.1 stays "0.1".
std::string formatBound(double x) {
  std::ostringstream s;
  s.precision(15);
  s << x;
  return s.str();
}

// The value as given, cut short, for "got ...".
std::string shownValue(const std::string& text) {
  if (text.empty()) return "an empty value";
  return text.size() > 40 ? text.substr(0, 37) + "..." : text;
}

bool parseDouble(const std::string& text, double& value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return !text.empty() && ec == std::errc() && ptr == end;
}

template <typename T>
bool parseInteger(const std::string& text, T& value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return !text.empty() && ec == std::errc() && ptr == end;
}

}  // namespace

CLI::Validator finiteIn(double lo, double hi, const std::string& expectation) {
  const std::string range = "[" + formatBound(lo) + ", " + formatBound(hi) + "]";
  const std::string expected = expectation.empty() ? "a finite number in " + range : expectation;
  return CLI::Validator(
      [lo, hi, expected](std::string& text) -> std::string {
        double v = 0.0;
        if (!parseDouble(text, v) || !std::isfinite(v) || v < lo || v > hi) {
          return "expected " + expected + ", got " + shownValue(text);
        }
        return {};
      },
      range);
}

CLI::Validator positiveUpTo(double hi) {
  const std::string range = "(0, " + formatBound(hi) + "]";
  return CLI::Validator(
      [hi, range](std::string& text) -> std::string {
        double v = 0.0;
        if (!parseDouble(text, v) || !std::isfinite(v) || !(v > 0.0) || v > hi) {
          return "expected a positive finite number in " + range + ", got " + shownValue(text);
        }
        return {};
      },
      range);
}

CLI::Validator integerIn(long long lo, long long hi, const std::string& expectation) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const std::string expected = expectation.empty() ? "an integer in " + range : expectation;
  return CLI::Validator(
      [lo, hi, expected](std::string& text) -> std::string {
        long long v = 0;
        if (!parseInteger(text, v) || v < lo || v > hi) {
          return "expected " + expected + ", got " + shownValue(text);
        }
        return {};
      },
      range);
}

CLI::Validator unsignedIn(std::uint64_t lo, std::uint64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        std::uint64_t v = 0;
        // from_chars for an unsigned type takes no sign: "-1" cannot wrap.
        if (!parseInteger(text, v) || v < lo || v > hi) {
          return "expected a non-negative integer in " + range + ", got " + shownValue(text);
        }
        return {};
      },
      range);
}

CLI::Validator seedValue() {
  return unsignedIn(0, std::numeric_limits<std::uint64_t>::max());
}

CLI::Validator helperPriority() {
  const std::string range = "0 or [1, " + std::to_string(kMaxHelperPriority) + "]";
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        int v = 0;
        if (!parseInteger(text, v) || v < 0 || v > kMaxHelperPriority) {
          return "expected 0 (normal scheduling) or a SCHED_FIFO priority from 1 to " +
                 std::to_string(kMaxHelperPriority) + ", below the engine's 80, got " +
                 shownValue(text);
        }
        return {};
      },
      range);
}

}  // namespace hapticon::cli
