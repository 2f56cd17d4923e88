// SPDX-License-Identifier: MIT
#include "hapticon/stream/command_arbiter.hpp"

#include <cmath>
#include <stdexcept>

#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {

CommandArbiter::CommandArbiter(Post post, double silence_s)
    : post_(std::move(post)), silence_s_(silence_s) {
  if (!post_) throw std::invalid_argument("command arbiter: no post function");
  if (!(silence_s > 0.0) || !std::isfinite(silence_s))
    throw std::invalid_argument(
        "command arbiter: silence must be a positive number of seconds, got " +
        std::to_string(silence_s));
}

int CommandArbiter::addSource(std::string name) {
  std::lock_guard lock(mutex_);
  const int id = next_id_++;
  sources_[id].name = std::move(name);
  return id;
}

bool CommandArbiter::removeSource(int source) {
  std::lock_guard lock(mutex_);
  if (sources_.erase(source) == 0) return false;
  if (owner_ == source) owner_ = 0;
  return true;
}

int CommandArbiter::ownerLocked(double now) const {
  if (owner_ == 0) return 0;
  const auto it = sources_.find(owner_);
  if (it == sources_.end() || now - it->second.last_post > silence_s_) return 0;
  return owner_;
}

std::uint32_t CommandArbiter::mappedSender(int source, std::uint32_t sender) {
  const auto [it, inserted] = senders_.try_emplace({source, sender}, next_sender_);
  if (inserted) ++next_sender_;
  return it->second;
}

bool CommandArbiter::post(int source, core::ExternalWrenchCommand cmd, double now) {
  std::lock_guard lock(mutex_);
  const auto it = sources_.find(source);
  if (it == sources_.end()) return false;
  const int current = ownerLocked(now);
  if (current != 0 && current != source) {
    ++it->second.refused;
    return false;
  }
  owner_ = source;
  cmd.sender = mappedSender(source, cmd.sender);
  post_(cmd);
  ++it->second.posted;
  it->second.last_post = now;
  return true;
}

void CommandArbiter::release(int source) {
  std::lock_guard lock(mutex_);
  if (owner_ == source) owner_ = 0;
}

int CommandArbiter::owner(double now) const {
  std::lock_guard lock(mutex_);
  return ownerLocked(now);
}

std::vector<CommandSourceStatus> CommandArbiter::sources(double now) const {
  std::lock_guard lock(mutex_);
  const int current = ownerLocked(now);
  std::vector<CommandSourceStatus> out;
  out.reserve(sources_.size());
  for (const auto& [id, s] : sources_)
    out.push_back({id, s.name, s.posted, s.refused, s.last_post, id == current});
  return out;
}

std::function<void(const core::ExternalWrenchCommand&)> CommandArbiter::sinkFor(int source) {
  return
      [this, source](const core::ExternalWrenchCommand& c) { post(source, c, monotonicSeconds()); };
}

}  // namespace hapticon::stream
