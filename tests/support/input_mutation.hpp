// SPDX-License-Identifier: MIT
#pragma once
// Seeded mutations of a valid input file for the readers' fuzz tests: byte flips, truncations,
// insertions of bytes that matter to a parser (quotes, brackets, commas, NUL, invalid UTF-8),
// deep nesting, huge and non-finite numbers, byte order marks and duplicated spans. The sizes
// stay bounded (at most the input plus about 200 kB), so no reader can be driven into a long
// run by the mutation itself. Deterministic: the same seed gives the same mutations on every
// platform (only rng() % n, no distributions).

#include <cstdint>
#include <random>
#include <string>

namespace hapticon::test {

class InputMutator {
 public:
  explicit InputMutator(std::uint64_t seed) : rng_(seed) {}

  // One to three mutations of `text`.
  std::string mutate(std::string text) {
    const int count = 1 + static_cast<int>(pick(3));
    for (int i = 0; i < count; ++i)
      text = mutateOnce(std::move(text));
    return text;
  }

  std::uint64_t pick(std::uint64_t n) { return n == 0 ? 0 : rng_() % n; }

 private:
  std::size_t position(const std::string& text) {
    return static_cast<std::size_t>(pick(text.size() + 1));
  }

  // text with `piece` at `at`, built anew (GCC 12's -Wrestrict misfires on std::string::insert).
  static std::string inserted(const std::string& text, std::size_t at, const std::string& piece) {
    std::string out;
    out.reserve(text.size() + piece.size());
    out.append(text, 0, at);
    out.append(piece);
    out.append(text, at, std::string::npos);
    return out;
  }

  std::string mutateOnce(std::string text) {
    static const char* const kTokens[] = {"\"",
                                          "{",
                                          "}",
                                          "[",
                                          "]",
                                          ",",
                                          ":",
                                          "\\",
                                          "\\u0000",
                                          "1e400",
                                          "-1e400",
                                          "1e308",
                                          "-0",
                                          "NaN",
                                          "null",
                                          "true",
                                          "\xff\xfe",
                                          "\xc3",
                                          "\n",
                                          "\r",
                                          "\t",
                                          "0x10",
                                          "9999999999999999999999",
                                          "\"\":",
                                          "#",
                                          "(",
                                          ")",
                                          "##",
                                          "R",
                                          "can0",
                                          "1700000000.123456"};
    switch (pick(10)) {
      case 0: {  // flip bytes
        if (text.empty()) return text;
        const int flips = 1 + static_cast<int>(pick(4));
        for (int f = 0; f < flips; ++f)
          text[static_cast<std::size_t>(pick(text.size()))] ^= static_cast<char>(1 + pick(255));
        return text;
      }
      case 1:  // truncate
        text.resize(position(text));
        return text;
      case 2: {  // insert a token
        const std::string token = kTokens[pick(sizeof kTokens / sizeof kTokens[0])];
        return inserted(text, position(text), token);
      }
      case 3:  // insert a NUL byte
        return inserted(text, position(text), std::string(1, '\0'));
      case 4: {  // deep nesting: up to 100 000 levels
        const std::size_t levels = 1 + static_cast<std::size_t>(pick(100000));
        const char open = pick(2) ? '[' : '{';
        std::string nest(levels, open);
        if (open == '[') nest += std::string(levels, ']');
        return inserted(text, position(text), nest);
      }
      case 5: {  // a number replaced by a huge or odd one
        const std::size_t digit = text.find_first_of("0123456789", position(text));
        if (digit == std::string::npos) return text;
        const std::size_t end = text.find_first_not_of("0123456789.eE+-", digit);
        static const char* const kNumbers[] = {"1e400",
                                               "-1e400",
                                               "1e308",
                                               "4.9e-324",
                                               "1e-400",
                                               "18446744073709551616",
                                               "-9223372036854775809",
                                               "nan",
                                               "inf",
                                               "1.5",
                                               "-1"};
        text.replace(digit, end == std::string::npos ? std::string::npos : end - digit,
                     kNumbers[pick(sizeof kNumbers / sizeof kNumbers[0])]);
        return text;
      }
      case 6:  // a byte order mark, at the start or elsewhere
        return inserted(text, pick(4) == 0 ? position(text) : 0, "\xEF\xBB\xBF");
      case 7: {  // duplicate a span (a key written twice, a line twice)
        const std::size_t from = position(text);
        const std::size_t length = static_cast<std::size_t>(pick(200));
        return inserted(text, position(text), text.substr(from, length));
      }
      case 8: {  // delete a span
        const std::size_t from = position(text);
        text.erase(from, static_cast<std::size_t>(pick(64)));
        return text;
      }
      default: {  // random bytes
        const std::size_t n = 1 + static_cast<std::size_t>(pick(32));
        std::string junk(n, '\0');
        for (char& c : junk)
          c = static_cast<char>(rng_());
        return inserted(text, position(text), junk);
      }
    }
  }

  std::mt19937_64 rng_;
};

}  // namespace hapticon::test
