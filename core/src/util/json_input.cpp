// SPDX-License-Identifier: MIT
// The bounded JSON parse (json_input.hpp): nlohmann's SAX parser driving a document builder of
// our own, which counts the depth, sees every key and every error with its byte position, and
// stops at the first problem before anything deeper is built.
#include "hapticon/core/util/json_input.hpp"

#include <algorithm>
#include <optional>
#include <vector>

#include "hapticon/core/util/input_file.hpp"

namespace hapticon::core {

namespace {

using Kind = JsonInputError::Kind;

// "line L, column C" of the byte at `offset` (0-based; the end of the text is one past it).
std::string placeOf(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  const std::string_view before = text.substr(0, offset);
  const std::size_t line =
      1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t last_newline = before.rfind('\n');
  const std::size_t column =
      last_newline == std::string_view::npos ? offset + 1 : offset - last_newline;
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// The offset of the bracket that opens level `depth` + 1; called only once the parser has found
// the text well-formed up to there, so brackets inside strings are the only ones to skip.
std::size_t offsetOfDepth(std::string_view text, int depth) {
  int level = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++level > depth) return i;
    } else if (c == ']' || c == '}') {
      --level;
    }
  }
  return text.size();
}

// nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error
// ..." without its prefix and place (ours is given separately).
std::string libraryMessage(const std::string& what) {
  std::string message = what;
  const auto bracket = message.find("] ");
  if (bracket != std::string::npos) message = message.substr(bracket + 2);
  const auto column = message.find("column ");
  const auto colon = column == std::string::npos ? std::string::npos : message.find(": ", column);
  if (message.rfind("parse error", 0) == 0 && colon != std::string::npos) {
    message = message.substr(colon + 2);
  }
  return message;
}

template <class JsonT>
class BoundedBuilder {
 public:
  using number_integer_t = typename JsonT::number_integer_t;
  using number_unsigned_t = typename JsonT::number_unsigned_t;
  using number_float_t = typename JsonT::number_float_t;
  using string_t = typename JsonT::string_t;
  using binary_t = typename JsonT::binary_t;

  BoundedBuilder(std::string_view text, int max_depth) : text_(text), max_depth_(max_depth) {}

  bool null() { return put(JsonT(nullptr)); }
  bool boolean(bool v) { return put(JsonT(v)); }
  bool number_integer(number_integer_t v) { return put(JsonT(v)); }
  bool number_unsigned(number_unsigned_t v) { return put(JsonT(v)); }
  bool number_float(number_float_t v, const string_t& /*text*/) { return put(JsonT(v)); }
  bool string(string_t& v) { return put(JsonT(std::move(v))); }
  bool binary(binary_t& v) { return put(JsonT::binary(std::move(v))); }

  bool start_object(std::size_t /*size*/) { return open(JsonT::object()); }
  bool start_array(std::size_t /*size*/) { return open(JsonT::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(string_t& k) {
    JsonT& object = *stack_.back();
    if (object.contains(k)) {
      std::string pointer;
      for (const std::string& token : path_)
        pointer += "/" + token;
      pointer += "/" + escape(k);
      fail(Kind::kDuplicateKey, pointer,
           "field \"" + k + "\" appears twice in the same object; expected it once");
      return false;
    }
    key_ = std::move(k);
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::json::exception& ex) {
    // The lexer counts the byte it stopped at: one past the text when it ran out.
    const std::size_t offset = position == 0 ? 0 : position - 1;
    if (complete_) {
      fail(Kind::kTrailingData, placeOf(text_, offset),
           "malformed JSON: more after the value; expected the end of the text");
    } else if (ex.id == 406) {  // out_of_range: "number overflow parsing '1e400'"
      // The lexer stopped just after the number: its first byte is the place.
      const std::size_t start = position >= last_token.size() ? position - last_token.size() : 0;
      fail(Kind::kOutOfRange, placeOf(text_, start),
           "malformed JSON: " + libraryMessage(ex.what()) +
               "; expected a number within a double's range");
    } else if (position > text_.size()) {
      fail(Kind::kTruncated, placeOf(text_, text_.size()),
           "malformed JSON: the text ends early; expected the rest of the value");
    } else {
      fail(Kind::kMalformed, placeOf(text_, offset),
           "malformed JSON: " + libraryMessage(ex.what()));
    }
    return false;
  }

  JsonT& root() { return root_; }
  bool failed() const { return error_kind_.has_value(); }
  bool complete() const { return complete_; }
  [[noreturn]] void raise() const {
    throw JsonInputError(*error_kind_, error_where_, error_message_);
  }

 private:
  static std::string escape(const std::string& key) {
    std::string out;
    for (char c : key) {
      if (c == '~') {
        out += "~0";
      } else if (c == '/') {
        out += "~1";
      } else {
        out += c;
      }
    }
    return out;
  }

  void fail(Kind kind, std::string where, std::string message) {
    if (error_kind_) return;
    error_kind_ = kind;
    error_where_ = std::move(where);
    error_message_ = std::move(message);
  }

  // Places a value in the open container (or at the root) and returns where it went.
  JsonT* place(JsonT&& value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    JsonT& parent = *stack_.back();
    if (parent.is_object()) return &(parent[key_] = std::move(value));
    parent.push_back(std::move(value));
    return &parent.back();
  }

  bool put(JsonT&& value) {
    place(std::move(value));
    if (stack_.empty()) complete_ = true;
    return true;
  }

  bool open(JsonT&& container) {
    if (static_cast<int>(stack_.size()) >= max_depth_) {
      fail(Kind::kTooDeep, placeOf(text_, offsetOfDepth(text_, max_depth_)),
           "nested deeper than " + std::to_string(max_depth_) +
               " levels; expected at most that many");
      return false;
    }
    if (!stack_.empty()) {
      const JsonT& parent = *stack_.back();
      path_.push_back(parent.is_object() ? escape(key_) : std::to_string(parent.size()));
    }
    stack_.push_back(place(std::move(container)));
    return true;
  }

  bool close() {
    stack_.pop_back();
    if (stack_.empty()) {
      complete_ = true;
    } else {
      path_.pop_back();
    }
    return true;
  }

  std::string_view text_;
  int max_depth_;
  JsonT root_;
  std::vector<JsonT*> stack_;
  std::vector<std::string> path_;  // pointer tokens of the open containers below the root
  string_t key_;
  bool complete_ = false;
  std::optional<Kind> error_kind_;
  std::string error_where_;
  std::string error_message_;
};

template <class JsonT>
JsonT parseBounded(std::string_view text, int max_depth) {
  text = stripUtf8Bom(text);
  // The library takes a NUL byte for the end of the text: what follows would be ignored.
  const std::size_t nul = text.find('\0');
  const std::string_view body = nul == std::string_view::npos ? text : text.substr(0, nul);
  BoundedBuilder<JsonT> builder(body, max_depth);
  JsonT::sax_parse(body.begin(), body.end(), &builder, nlohmann::json::input_format_t::json, true);
  if (builder.failed()) {
    if (nul == std::string_view::npos) builder.raise();
    try {
      builder.raise();
    } catch (const JsonInputError& e) {
      if (e.kind() != Kind::kTruncated) throw;
    }
    throw JsonInputError(Kind::kMalformed, placeOf(text, nul),
                         "malformed JSON: a NUL byte inside the value; expected JSON text");
  }
  if (nul != std::string_view::npos) {
    throw JsonInputError(
        Kind::kTrailingData, placeOf(text, nul),
        "malformed JSON: a NUL byte after the value; expected the end of the text");
  }
  return std::move(builder.root());
}

}  // namespace

nlohmann::json parseJsonInput(std::string_view text, int max_depth) {
  return parseBounded<nlohmann::json>(text, max_depth);
}

nlohmann::ordered_json parseOrderedJsonInput(std::string_view text, int max_depth) {
  return parseBounded<nlohmann::ordered_json>(text, max_depth);
}

}  // namespace hapticon::core
