// SPDX-License-Identifier: MIT
#pragma once
// Reading a file the user named (a description, a scene, a recording, a sidecar, a preset, a
// candump log): one place that refuses what is not a regular file of a sane size before reading
// a byte of it, so that a named pipe, a directory or a 2 GB file is an error within a second,
// never a hang or a run through gigabytes of memory.
//
// Threads: any; file I/O, never on the real-time path.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hapticon::core {

// what() is "PATH: what is wrong, expected what", e.g.
// "scene.json: a directory, expected a regular file".
class InputFileError : public std::runtime_error {
 public:
  InputFileError(const std::string& path, const std::string& message)
      : std::runtime_error(path + ": " + message), path_(path), message_(message) {}
  const std::string& path() const { return path_; }
  const std::string& message() const { return message_; }

 private:
  std::string path_;
  std::string message_;
};

// Size bounds of the files the product reads [bytes]: each far above any real file of its kind.
inline constexpr std::uintmax_t kMaxJsonFileBytes = 16u
                                                    << 20;  // descriptions, CAN mappings, presets
inline constexpr std::uintmax_t kMaxSidecarFileBytes = 1u << 20;       // FILE.csv.meta.json
inline constexpr std::uintmax_t kMaxRecordingFileBytes = 1024u << 20;  // CSV recordings
inline constexpr std::uintmax_t kMaxCandumpFileBytes = 256u << 20;     // candump logs

// The whole content of `path`. Throws InputFileError when it does not exist, cannot be opened,
// is not a regular file (a directory, a named pipe, a device: refused without blocking), or is
// larger than `max_bytes`; `kind` names what the file should be ("a scene file") in the message.
std::string readInputFile(const std::string& path, std::uintmax_t max_bytes, std::string_view kind);

// `text` without a leading UTF-8 byte order mark (EF BB BF), which some editors write.
std::string_view stripUtf8Bom(std::string_view text);

}  // namespace hapticon::core
