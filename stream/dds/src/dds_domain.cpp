// SPDX-License-Identifier: MIT
#include "hapticon/dds/dds_domain.hpp"

#include <dds/dds.h>

#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <type_traits>

namespace hapticon::dds {

static_assert(std::is_same_v<Entity, dds_entity_t>);

namespace {

std::mutex& registryMutex() {
  static std::mutex m;
  return m;
}

std::map<int, std::weak_ptr<DdsDomain>>& registry() {
  static std::map<int, std::weak_ptr<DdsDomain>> r;
  return r;
}

}  // namespace

std::string retcodeText(std::int32_t rc) {
  return std::string(dds_strretcode(rc)) + " (" + std::to_string(rc) + ")";
}

std::string loopbackConfig() {
  return "<CycloneDDS xmlns=\"https://cdds.io/config\">"
         "<Domain Id=\"any\">"
         "<General>"
         "<Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast>"
         "</General>"
         "<Discovery>"
         "<ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>" +
         std::to_string(kMaxAutoParticipantIndex) +
         "</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers>"
         "</Discovery>"
         "</Domain>"
         "</CycloneDDS>";
}

std::shared_ptr<DdsDomain> DdsDomain::open(const DdsOptions& options) {
  if (options.domain < 0 || options.domain > kMaxDomain) {
    throw DdsError("dds: domain id " + std::to_string(options.domain) + " out of range (0 to " +
                   std::to_string(kMaxDomain) + ")");
  }
  std::string config;
  std::string origin;
  const bool loopback = options.config_file.empty();
  if (loopback) {
    config = loopbackConfig();
    origin = "loopback 127.0.0.1";
  } else {
    std::ifstream f(options.config_file, std::ios::binary);
    if (!f) {
      throw DdsError("dds: cannot read the configuration file '" + options.config_file + "'");
    }
    std::ostringstream text;
    text << f.rdbuf();
    config = text.str();
    if (config.find('<') == std::string::npos) {
      throw DdsError("dds: the configuration file '" + options.config_file +
                     "' holds no XML (expected a Cyclone DDS <CycloneDDS> document)");
    }
    origin = "config " + options.config_file;
  }

  std::lock_guard lock(registryMutex());
  auto& slot = registry()[options.domain];
  if (auto existing = slot.lock()) {
    if (existing->config_ != config) {
      throw DdsError("dds: domain " + std::to_string(options.domain) +
                     " is already open in this process with another configuration (" +
                     existing->origin_ + ")");
    }
    return existing;
  }
  const dds_entity_t d =
      dds_create_domain(static_cast<dds_domainid_t>(options.domain), config.c_str());
  if (d < 0) {
    throw DdsError("dds: creating domain " + std::to_string(options.domain) + " with " + origin +
                   " failed: " + retcodeText(d) +
                   (loopback ? "" : " (is the file a valid Cyclone DDS configuration?)"));
  }
  std::shared_ptr<DdsDomain> out(
      new DdsDomain(options.domain, std::move(config), loopback, std::move(origin), d));
  slot = out;
  return out;
}

DdsDomain::DdsDomain(int id, std::string config, bool loopback, std::string origin, Entity domain)
    : id_(id),
      config_(std::move(config)),
      loopback_(loopback),
      origin_(std::move(origin)),
      domain_(domain) {}

DdsDomain::~DdsDomain() {
  std::lock_guard lock(registryMutex());
  dds_delete(domain_);
  const auto it = registry().find(id_);
  if (it != registry().end() && it->second.expired()) registry().erase(it);
}

std::string DdsDomain::describe() const {
  return "dds domain " + std::to_string(id_) + " (" + origin_ + ")";
}

Entity DdsDomain::createParticipant() const {
  const dds_entity_t p = dds_create_participant(static_cast<dds_domainid_t>(id_), nullptr, nullptr);
  if (p < 0) {
    throw DdsError("dds: creating a participant in domain " + std::to_string(id_) +
                   " failed: " + retcodeText(p));
  }
  return p;
}

}  // namespace hapticon::dds
