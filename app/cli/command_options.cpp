// SPDX-License-Identifier: MIT
#include "command_options.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cli_app.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_command.hpp"
#endif

namespace hapticon::cli {

namespace {

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * n)));
  return sorted[std::min(rank, sorted.size()) - 1];
}

nlohmann::json receiverJson(const stream::CommandReceiverStatus& st) {
  const stream::CommandCounts& c = st.counts;
  nlohmann::json malformed = nlohmann::json::object();
  for (std::size_t i = 1; i < c.malformed.size(); ++i) {
    if (c.malformed[i] != 0)
      malformed[std::string(stream::toString(static_cast<stream::DecodeError>(i)))] =
          c.malformed[i];
  }
  nlohmann::json doc;
  doc["datagrams"] = c.datagrams;
  doc["accepted"] = c.accepted;
  doc["dropped"] = {{"total", c.droppedTotal()},
                    {"malformed", c.malformedTotal()},
                    {"duplicate", c.duplicate},
                    {"out_of_order", c.out_of_order},
                    {"stale", c.stale},
                    {"future", c.future},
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
  if (!st.last_error.ok()) {
    doc["last_error"] = std::string(stream::toString(st.last_error.error)) + ": " +
                        st.last_error.detail;
  }
  return doc;
}

}  // namespace

#ifdef HAPTICON_WITH_DDS
struct CommandPort::DdsSide {
  std::unique_ptr<dds::DdsCommandReceiver> receiver;
};
#else
struct CommandPort::DdsSide {};
#endif

void addCommandOptions(CLI::App* sub, CommandOptions& o) {
  sub->add_option("--command", o.specs,
                  "Receive external wrench commands on FORMAT:HOST:PORT over UDP (json or bin, "
                  "docs/streams.md, \"Commands in\"), rendered at the handle while force output "
                  "is on, under the description's caps, rate limit and timeout; HOST 127.0.0.1 "
                  "or localhost unless --allow-remote. Or dds: geometry_msgs/WrenchStamped on "
                  "the DDS topic rt/hapticon/wrench_command (--dds-domain, --dds-config). "
                  "Repeatable (one UDP port and dds); one source at a time")
      ->type_name("SPEC");
}

CommandTargets parseCommandOptions(const CommandOptions& o, bool allow_remote) {
  CommandTargets t;
  for (const std::string& spec : o.specs) {
    if (isDdsSpec(spec)) {
      requireDds("--command");
      if (t.dds) throw CliError("--command: dds given twice, at most once");
      t.dds = true;
      continue;
    }
    if (t.udp) {
      throw CliError("--command: a second UDP command port '" + spec + "' (at most one, besides "
                     "dds)");
    }
    try {
      t.udp = stream::parseEndpoint(spec, allow_remote);
    } catch (const stream::EndpointError& e) {
      throw CliError(std::string("--command: ") + e.what());
    }
  }
  return t;
}

CommandPort::CommandPort(core::Engine& engine, const CommandTargets& at,
                         const DdsCliOptions& dds_options)
    : endpoint_(at.udp), dds_(std::make_unique<DdsSide>()) {
  sub_ = engine.subscribe();
  if (!sub_) throw std::runtime_error("--command: no telemetry subscription left for the monitor");
  latencies_.reserve(1 << 20);
  arbiter_ = std::make_unique<stream::CommandArbiter>(
      [&engine](const core::ExternalWrenchCommand& c) { engine.postExternalWrench(c); });
  if (at.udp) {
    const int source = arbiter_->addSource("udp " + at.udp->toString());
    try {
      receiver_ = std::make_unique<stream::CommandReceiver>(*at.udp, arbiter_->sinkFor(source));
    } catch (const stream::SocketError& e) {
      throw std::runtime_error(std::string("--command: ") + e.what());
    }
  }
  if (at.dds) {
#ifdef HAPTICON_WITH_DDS
    auto domain = openDdsDomain(dds_options);
    const int source = arbiter_->addSource("dds");
    dds::DdsCommandOptions o;
    o.check_stale = domain->loopback();  // another configuration may bring other clocks
    try {
      dds_->receiver = std::make_unique<dds::DdsCommandReceiver>(std::move(domain),
                                                                 arbiter_->sinkFor(source), o);
    } catch (const dds::DdsError& e) {
      throw std::runtime_error(std::string("--command dds: ") + e.what());
    }
#else
    (void)dds_options;
    requireDds("--command");
#endif
  }
}

CommandPort::~CommandPort() {
  stop();
}

void CommandPort::start() {
  if (receiver_) receiver_->start();
#ifdef HAPTICON_WITH_DDS
  if (dds_->receiver) dds_->receiver->start();
#endif
  stop_.store(false);
  thread_ = std::thread([this] { monitor(); });
}

void CommandPort::stop() {
  if (receiver_) receiver_->stop();
#ifdef HAPTICON_WITH_DDS
  if (dds_ && dds_->receiver) dds_->receiver->stop();
#endif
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
  nlohmann::json doc;
  nlohmann::json dds_doc;
#ifdef HAPTICON_WITH_DDS
  if (dds_->receiver) {
    const stream::CommandReceiverStatus st = dds_->receiver->status();
    dds_doc = receiverJson(st);
    dds_doc["endpoint"] = st.endpoint;
    dds_doc["format"] = "dds";
  }
#endif
  if (receiver_) {
    doc = receiverJson(receiver_->status());
    doc["endpoint"] = endpoint_->toString();
    doc["format"] = std::string(stream::toString(endpoint_->format));
    if (!dds_doc.is_null()) doc["dds"] = dds_doc;
  } else {
    doc = dds_doc;
  }
  doc["engine"] = {{"accepted", last_.accepted},
                   {"stale", last_.stale},
                   {"timeouts", last_.timeouts},
                   {"fading_cycles", fading_cycles_},
                   {"samples_seen", samples_}};
  nlohmann::json sources = nlohmann::json::array();
  for (const stream::CommandSourceStatus& src : arbiter_->sources(stream::monotonicSeconds()))
    sources.push_back({{"name", src.name}, {"posted", src.posted}, {"refused", src.refused}});
  doc["sources"] = sources;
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
