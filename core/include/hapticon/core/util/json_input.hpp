// SPDX-License-Identifier: MIT
#pragma once
// Parsing JSON the product did not write (files the user names, datagrams from a client): one
// parser for every reader, which refuses before the document is built what the JSON library
// alone would accept or die on:
//   - nesting deeper than a bound (the library's dump, copy and comparison recurse: 70 000
//     levels overflow the stack);
//   - a key written twice in one object (the library keeps the last silently);
//   - a number beyond a double's range (1e400), with its place;
//   - anything after the value, a NUL byte included (the library stops at a NUL).
// Every error names the place: "line L, column C" (bytes, as the library counts), or the JSON
// pointer of a duplicate key.
//
// Threads: any. Allocates; not for the real-time path.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hapticon::core {

// Deeper than any file or packet of the product (a description nests 5 levels).
inline constexpr int kMaxJsonDepth = 64;

class JsonInputError : public std::runtime_error {
 public:
  enum class Kind {
    kMalformed,     // not JSON
    kTruncated,     // the text ends before the value does
    kTrailingData,  // something after a complete value (a NUL byte included)
    kTooDeep,       // nested deeper than the bound
    kDuplicateKey,  // a key twice in one object
    kOutOfRange,    // a number beyond a double's range
  };
  JsonInputError(Kind kind, std::string where, std::string message)
      : std::runtime_error(where + ": " + message),
        kind_(kind),
        where_(std::move(where)),
        message_(std::move(message)) {}

  Kind kind() const { return kind_; }
  // "line 3, column 14", or a JSON pointer ("/wall/normal") for a duplicate key.
  const std::string& where() const { return where_; }
  // What is wrong and what was expected.
  const std::string& message() const { return message_; }

 private:
  Kind kind_;
  std::string where_;
  std::string message_;
};

// Parses `text` (a UTF-8 byte order mark at the start is skipped); throws JsonInputError.
nlohmann::json parseJsonInput(std::string_view text, int max_depth = kMaxJsonDepth);
// The same, keeping the keys in the file's order.
nlohmann::ordered_json parseOrderedJsonInput(std::string_view text, int max_depth = kMaxJsonDepth);

}  // namespace hapticon::core
