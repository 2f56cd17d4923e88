// SPDX-License-Identifier: MIT
#include "dds_options.hpp"

#include "cli_app.hpp"
#include "option_checks.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_domain.hpp"
#include "hapticon/dds/dds_publisher.hpp"
#include "hapticon/dds/topics.hpp"
#endif

namespace hapticon::cli {

void addDdsOptions(CLI::App* sub, DdsCliOptions& o) {
  sub->add_option("--dds-domain", o.domain,
                  "DDS domain id of the dds streams and commands, 0 to 232 (a ROS 2 node's "
                  "ROS_DOMAIN_ID)")
      ->check(integerIn(0, 232, "a domain id from 0 to 232"));
  sub->add_option("--dds-config", o.config,
                  "Cyclone DDS XML configuration file for DDS (default: loopback only, multicast "
                  "off, peer 127.0.0.1; the environment's CYCLONEDDS_URI is never read)")
      ->type_name("FILE");
}

bool ddsAvailable() {
#ifdef HAPTICON_WITH_DDS
  return true;
#else
  return false;
#endif
}

void requireDds(const std::string& option) {
  if (!ddsAvailable()) {
    throw CliError(option +
                   ": dds is not available: this hapticon-cli was built without the DDS "
                   "transport (HAPTICON_WITH_DDS off; it needs Cyclone DDS, cyclonedds-dev)");
  }
}

#ifdef HAPTICON_WITH_DDS

std::shared_ptr<dds::DdsDomain> openDdsDomain(const DdsCliOptions& o) {
  if (o.domain < 0 || o.domain > dds::kMaxDomain) {
    throw CliError("--dds-domain: expected a domain id from 0 to " +
                   std::to_string(dds::kMaxDomain) + ", got " + std::to_string(o.domain));
  }
  try {
    return dds::DdsDomain::open({o.domain, o.config});
  } catch (const dds::DdsError& e) {
    throw CliError(std::string(o.config.empty() ? "--dds-domain: " : "--dds-config: ") + e.what());
  }
}

struct DdsStream::Impl {
  std::unique_ptr<dds::DdsStatePublisher> publisher;
};

DdsStream::DdsStream(core::Engine& engine, const DdsCliOptions& o, double rate_hz, int priority)
    : impl_(std::make_unique<Impl>()) {
  auto domain = openDdsDomain(o);
  auto sub = engine.subscribe();
  if (!sub) throw std::runtime_error("--stream dds: no telemetry subscription left");
  dds::DdsPublisherOptions po;
  po.rate_hz = rate_hz;
  po.rt_priority = priority;
  try {
    impl_->publisher =
        std::make_unique<dds::DdsStatePublisher>(std::move(domain), std::move(sub), po);
  } catch (const dds::DdsError& e) {
    throw std::runtime_error(std::string("--stream dds: ") + e.what());
  }
}

nlohmann::json DdsStream::report() const {
  const dds::DdsPublisherStatus s = impl_->publisher->status();
  nlohmann::json j{{"domain", s.domain},
                   {"topics",
                    {dds::kPoseTopic, dds::kTwistTopic, dds::kAccelTopic, dds::kJointStatesTopic,
                     dds::kStateTopic}},
                   {"rate_hz", s.rate_hz},
                   {"published", s.published},
                   {"failed", s.failed},
                   {"skipped", s.skipped},
                   {"superseded", s.superseded},
                   {"stale", s.stale},
                   {"dropped", s.dropped},
                   {"scheduler", s.scheduler}};
  j["last_error"] = s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error);
  return j;
}

void DdsStream::stop() {
  impl_->publisher->stop();
}

#else

std::shared_ptr<dds::DdsDomain> openDdsDomain(const DdsCliOptions&) {
  requireDds("dds");
  return nullptr;
}

struct DdsStream::Impl {};

DdsStream::DdsStream(core::Engine&, const DdsCliOptions&, double, int) {
  requireDds("--stream");
}

nlohmann::json DdsStream::report() const {
  return nullptr;
}

void DdsStream::stop() {}

#endif

DdsStream::~DdsStream() = default;

}  // namespace hapticon::cli
