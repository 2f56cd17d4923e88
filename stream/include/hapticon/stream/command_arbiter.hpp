// SPDX-License-Identifier: MIT
#pragma once
// CommandArbiter: the one way into the engine's external wrench slot (Engine::postExternalWrench)
// for every command source: the UDP command port (CommandReceiver), DDS, the console's haptic
// scene. The engine's slot has one writer; the arbiter serialises the sources under a mutex, so
// the slot sees one writer whatever the number of sources, and applies "one sender at a time"
// across them: the source that posted last owns the slot until it has been silent for
// `silence_s` or releases it; another source's commands are refused and counted meanwhile.
//
// Each source keeps its own sender ids (CommandReceiver numbers its clients 1, 2, ...); the
// arbiter maps (source, sender) to a sender id of its own before posting, so that the engine's
// per-sender sequence check never mixes two sources' sequences.
//
// Threads: any. post() takes a short mutex (never called on the engine's real-time thread, which
// only takes from the slot). The Post function runs under that mutex.

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "hapticon/core/engine/external_wrench.hpp"

namespace hapticon::stream {

struct CommandSourceStatus {
  int id = 0;
  std::string name;           // "udp json:127.0.0.1:9871", "dds", "scene"
  std::uint64_t posted = 0;   // commands passed to the engine
  std::uint64_t refused = 0;  // refused while another source owned the slot
  double last_post = 0.0;     // CLOCK_MONOTONIC of the last command passed [s] (0: never)
  bool owner = false;         // holds the slot now
};

class CommandArbiter {
 public:
  using Post = std::function<void(const core::ExternalWrenchCommand&)>;

  // post: where accepted commands go (the engine's slot). silence_s > 0 (std::invalid_argument
  // otherwise).
  explicit CommandArbiter(Post post, double silence_s = 0.5);

  // A new source and its id (1, 2, ...). name is for display.
  int addSource(std::string name);
  // Forgets a source (releasing the slot if it held it); false when unknown.
  bool removeSource(int source);

  // One command from `source` at `now` [s, CLOCK_MONOTONIC]. True when passed to the engine
  // (the source owns the slot, or took it over from a silent or absent owner); false when another
  // source owns it, or the source is unknown. The command's sender is remapped (see above).
  bool post(int source, core::ExternalWrenchCommand cmd, double now);
  // Gives the slot up at once (a scene switched off); the held command then times out and fades
  // in the engine, as any command that stops coming.
  void release(int source);

  int owner(double now) const;  // 0: none
  std::vector<CommandSourceStatus> sources(double now) const;

  // A sink for one source, in the shape CommandReceiver and the other sources take: it posts
  // with monotonicSeconds() as `now`.
  std::function<void(const core::ExternalWrenchCommand&)> sinkFor(int source);

 private:
  struct Source {
    std::string name;
    std::uint64_t posted = 0;
    std::uint64_t refused = 0;
    double last_post = 0.0;
  };
  int ownerLocked(double now) const;
  std::uint32_t mappedSender(int source, std::uint32_t sender);

  Post post_;
  double silence_s_;
  mutable std::mutex mutex_;
  std::map<int, Source> sources_;
  int next_id_ = 1;
  int owner_ = 0;
  std::map<std::pair<int, std::uint32_t>, std::uint32_t> senders_;
  std::uint32_t next_sender_ = 1;
};

}  // namespace hapticon::stream
