// SPDX-License-Identifier: MIT
#pragma once
// The DDS domain Hapticon's topics live in (Eclipse Cyclone DDS), and its exposure.
//
// Default configuration: loopbackConfig(), a Cyclone XML configuration passed to the domain
// explicitly, so the environment's CYCLONEDDS_URI is never read: the loopback interface
// (127.0.0.1) only, multicast off, discovery by unicast to the peer 127.0.0.1, participant index
// automatic (up to kMaxAutoParticipantIndex participants on the machine in the domain). Nothing
// leaves the machine. Another configuration is the operator's explicit choice (DdsOptions::
// config_file, the CLI's --dds-config FILE), as --allow-remote is for the UDP endpoints.
//
// A ROS 2 node sees the topics when its rmw_cyclonedds_cpp uses the same configuration (its
// CYCLONEDDS_URI pointing to a file with loopbackConfig()'s text) and the same domain
// (ROS_DOMAIN_ID); docs/dds.md says how.
//
// One process holds one Cyclone domain per domain id; DdsDomain::open shares it among the
// publisher, the receivers and the senders of the process (the tests put a publisher and a
// subscriber in one process). Each of them creates its own participant in it.
//
// Threads: open() and the participants from any thread (a process-wide mutex).

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace hapticon::dds {

inline constexpr int kDefaultDomain = 0;
inline constexpr int kMaxDomain = 232;  // Cyclone's (and ROS 2's) highest usable domain id
inline constexpr int kMaxAutoParticipantIndex = 32;

// A Cyclone entity handle (dds_entity_t).
using Entity = std::int32_t;

// A DDS call that failed: what() names the call, the entity or topic, and Cyclone's reason.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DdsOptions {
  int domain = kDefaultDomain;  // 0..kMaxDomain
  std::string config_file;      // empty: loopbackConfig(); else a Cyclone XML file (explicit)
};

// The default configuration's XML text (see above).
std::string loopbackConfig();

class DdsDomain {
 public:
  // The process's domain `options.domain`, created with the configuration asked for on first use
  // and shared afterwards. Throws DdsError for a domain id out of range, an unreadable or refused
  // configuration, or a domain already open in this process with another configuration.
  static std::shared_ptr<DdsDomain> open(const DdsOptions& options = {});
  ~DdsDomain();
  DdsDomain(const DdsDomain&) = delete;
  DdsDomain& operator=(const DdsDomain&) = delete;

  int id() const { return id_; }
  bool loopback() const { return loopback_; }  // the default configuration
  const std::string& config() const { return config_; }
  // "dds domain 0 (loopback 127.0.0.1)" or "dds domain 0 (config FILE)".
  std::string describe() const;

  // A new participant in this domain (dds_delete it when done; the domain outlives it as long
  // as the caller holds the DdsDomain). Throws DdsError.
  Entity createParticipant() const;

 private:
  DdsDomain(int id, std::string config, bool loopback, std::string origin, Entity domain);
  int id_;
  std::string config_;
  bool loopback_;
  std::string origin_;
  Entity domain_;
};

// A Cyclone return code as text ("DDS_RETCODE_ERROR ...").
std::string retcodeText(std::int32_t rc);

}  // namespace hapticon::dds
