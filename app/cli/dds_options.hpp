// SPDX-License-Identifier: MIT
#pragma once
// The DDS options shared by run, stream-echo and send-wrench: --dds-domain N and
// --dds-config FILE (an explicit Cyclone DDS configuration instead of the loopback one; the
// environment's CYCLONEDDS_URI is never read), and run's DDS state publisher (--stream dds).
// The DDS spec is the word "dds" where a UDP endpoint would go: --stream dds, --command dds,
// stream-echo --listen dds, send-wrench --to dds.
//
// Built without DDS (HAPTICON_WITH_DDS off), the options still parse and a DDS spec is refused
// with an error that says so.

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "hapticon/core/engine/engine.hpp"

namespace hapticon::dds {
class DdsDomain;
}

namespace hapticon::cli {

struct DdsCliOptions {
  int domain = 0;      // --dds-domain
  std::string config;  // --dds-config (empty: the loopback configuration)
};

void addDdsOptions(CLI::App* sub, DdsCliOptions& o);

// True for the DDS spec "dds".
inline bool isDdsSpec(std::string_view spec) {
  return spec == "dds";
}
// True when this build has the DDS transport.
bool ddsAvailable();
// CliError("<option>: ...") when this build has no DDS transport.
void requireDds(const std::string& option);

// The process's DDS domain for the options; CliError ("--dds-domain: ...", "--dds-config: ...")
// when it cannot be opened.
std::shared_ptr<dds::DdsDomain> openDdsDomain(const DdsCliOptions& o);

// run --stream dds: the DDS state publisher on its own telemetry subscription.
class DdsStream {
 public:
  // rate_hz: --stream-rate; priority: --stream-priority. std::runtime_error when the
  // subscription or the DDS entities cannot be had.
  DdsStream(core::Engine& engine, const DdsCliOptions& o, double rate_hz, int priority);
  ~DdsStream();
  DdsStream(const DdsStream&) = delete;
  DdsStream& operator=(const DdsStream&) = delete;
  void stop();
  // {"domain", "topics": [...], "rate_hz", "published", "failed", "skipped", "superseded",
  //  "stale", "dropped", "last_error", "scheduler"}
  nlohmann::json report() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hapticon::cli
