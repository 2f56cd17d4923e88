// SPDX-License-Identifier: MIT
#include "command_options.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cli_app.hpp"

namespace hapticon::cli {

namespace {

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * n)));
  return sorted[std::min(rank, sorted.size()) - 1];
}

}  // namespace

void addCommandOptions(CLI::App* sub, CommandOptions& o) {
  sub->add_option("--command", o.spec,
                  "Receive external wrench commands on FORMAT:HOST:PORT over UDP (json or bin, "
                  "docs/streams.md, \"Commands in\"), rendered at the handle while force output "
                  "is on, under the description's caps, rate limit and timeout; HOST 127.0.0.1 "
                  "or localhost unless --allow-remote")
      ->type_name("SPEC");
}

std::optional<stream::Endpoint> parseCommandOptions(const CommandOptions& o, bool allow_remote) {
  if (o.spec.empty()) return std::nullopt;
  try {
    return stream::parseEndpoint(o.spec, allow_remote);
  } catch (const stream::EndpointError& e) {
    throw CliError(std::string("--command: ") + e.what());
  }
}

CommandPort::CommandPort(core::Engine& engine, const stream::Endpoint& at)
    : endpoint_(at),
      arbiter_([&engine](const core::ExternalWrenchCommand& c) { engine.postExternalWrench(c); }) {
  sub_ = engine.subscribe();
  if (!sub_) throw std::runtime_error("--command: no telemetry subscription left for the monitor");
  latencies_.reserve(1 << 20);
  source_ = arbiter_.addSource("udp " + at.toString());
  try {
    receiver_ = std::make_unique<stream::CommandReceiver>(at, arbiter_.sinkFor(source_));
  } catch (const stream::SocketError& e) {
    throw std::runtime_error(std::string("--command: ") + e.what());
  }
}

CommandPort::~CommandPort() {
  stop();
}

void CommandPort::start() {
  receiver_->start();
  stop_.store(false);
  thread_ = std::thread([this] { monitor(); });
}

void CommandPort::stop() {
  if (receiver_) receiver_->stop();
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void CommandPort::take(const core::TelemetrySample& s) {
  ++samples_;
  const core::ExternalWrenchTelemetry& e = s.external;
  if (e.fresh && e.t_send > 0.0 && latencies_.size() < latencies_.capacity())
    latencies_.push_back(e.t_written - e.t_send);
  if (e.fading) ++fading_cycles_;
  last_ = e;
}

void CommandPort::monitor() {
  const auto each = [this](const core::TelemetrySample& s) { take(s); };
  while (!stop_.load(std::memory_order_relaxed)) {
    if (sub_->drain(each) == 0) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  sub_->drain(each);
}

nlohmann::json CommandPort::report() const {
  const stream::CommandReceiverStatus st = receiver_->status();
  const stream::CommandCounts& c = st.counts;
  nlohmann::json malformed = nlohmann::json::object();
  for (std::size_t i = 1; i < c.malformed.size(); ++i) {
    if (c.malformed[i] != 0)
      malformed[std::string(stream::toString(static_cast<stream::DecodeError>(i)))] =
          c.malformed[i];
  }
  nlohmann::json doc;
  doc["endpoint"] = endpoint_.toString();
  doc["format"] = std::string(stream::toString(endpoint_.format));
  doc["datagrams"] = c.datagrams;
  doc["accepted"] = c.accepted;
  doc["dropped"] = {{"total", c.droppedTotal()},
                    {"malformed", c.malformedTotal()},
                    {"duplicate", c.duplicate},
                    {"out_of_order", c.out_of_order},
                    {"stale", c.stale},
                    {"other_sender", c.other_sender},
                    {"malformed_by_reason", malformed}};
  doc["senders"] = c.senders;
  if (st.client.present) {
    doc["client"] = {{"address", st.client.address},   {"sender", st.client.sender},
                     {"accepted", st.client.accepted}, {"rate_hz", st.client.rate_hz},
                     {"age_s", st.client.age},         {"last_seq", st.client.last_seq}};
  } else {
    doc["client"] = nullptr;
  }
  for (const stream::CommandSourceStatus& src : arbiter_.sources(stream::monotonicSeconds())) {
    if (src.id == source_)
      doc["arbiter"] = {{"source", src.name}, {"posted", src.posted}, {"refused", src.refused}};
  }
  doc["engine"] = {{"accepted", last_.accepted},
                   {"stale", last_.stale},
                   {"timeouts", last_.timeouts},
                   {"fading_cycles", fading_cycles_},
                   {"samples_seen", samples_}};
  std::vector<double> l = latencies_;
  std::sort(l.begin(), l.end());
  if (l.empty()) {
    doc["latency_us"] = {{"count", 0}, {"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  } else {
    doc["latency_us"] = {{"count", l.size()},
                         {"p50", percentile(l, 0.50) * 1e6},
                         {"p99", percentile(l, 0.99) * 1e6},
                         {"max", l.back() * 1e6}};
  }
  return doc;
}

}  // namespace hapticon::cli
