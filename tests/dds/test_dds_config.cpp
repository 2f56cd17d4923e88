// SPDX-License-Identifier: MIT
// The DDS domain's exposure: the default configuration is loopback only (127.0.0.1 and no other
// address, multicast off, the peer 127.0.0.1), the environment's CYCLONEDDS_URI is not read,
// and bad domain ids, unreadable or non-XML configuration files and a second configuration for
// an open domain are refused with errors that say what and where.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>

#include "dds_test_support.hpp"
#include "hapticon/dds/dds_domain.hpp"

namespace hapticon::dds {
namespace {

TEST(DdsStreamConfig, TheDefaultConfigurationIsLoopbackOnlyWithoutMulticast) {
  const std::string c = loopbackConfig();
  // Every IPv4 address in it is 127.0.0.1, and it names at least the interface and the peer.
  const std::regex ipv4(R"((\d{1,3})\.(\d{1,3})\.(\d{1,3})\.(\d{1,3}))");
  int addresses = 0;
  for (auto it = std::sregex_iterator(c.begin(), c.end(), ipv4); it != std::sregex_iterator();
       ++it) {
    EXPECT_EQ(it->str(), "127.0.0.1");
    ++addresses;
  }
  EXPECT_GE(addresses, 2);
  EXPECT_NE(c.find("<NetworkInterface address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(c.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(c.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  // No multicast of any kind: no other AllowMulticast value, no multicast address or setting.
  EXPECT_EQ(c.find("<AllowMulticast>true"), std::string::npos);
  EXPECT_EQ(c.find("spdp"), std::string::npos);
  EXPECT_EQ(c.find("MulticastRecvNetworkInterfaceAddresses"), std::string::npos);
  EXPECT_EQ(c.find("SPDPMulticastAddress"), std::string::npos);
  EXPECT_EQ(c.find("239."), std::string::npos);
  EXPECT_NE(c.find("<MaxAutoParticipantIndex>" + std::to_string(kMaxAutoParticipantIndex)),
            std::string::npos);
}

// The file a ROS 2 node's CYCLONEDDS_URI points to says what the built-in configuration says:
// the same text once the comment and the layout's white space are gone.
TEST(DdsStreamConfig, TheShippedConfigurationFileIsTheBuiltInOne) {
  std::ifstream f(std::string(HAPTICON_TEST_RESOURCE_DIR) + "/dds/cyclonedds-loopback.xml");
  ASSERT_TRUE(f) << "resources/dds/cyclonedds-loopback.xml";
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex("<!--[\\s\\S]*?-->"), "");
  text = std::regex_replace(text, std::regex(">\\s+<"), "><");
  text = std::regex_replace(text, std::regex("^\\s+|\\s+$"), "");
  EXPECT_EQ(text, loopbackConfig());
}

TEST(DdsStreamConfig, TheEnvironmentsCycloneddsUriIsNotRead) {
  // A URI that would make Cyclone fail if it were read.
  ::setenv("CYCLONEDDS_URI", "file:///nonexistent/hapticon-test-cyclonedds.xml", 1);
  DdsOptions o;
  o.domain = test::testDomain(0);
  std::shared_ptr<DdsDomain> d;
  ASSERT_NO_THROW(d = DdsDomain::open(o));
  EXPECT_TRUE(d->loopback());
  EXPECT_EQ(d->config(), loopbackConfig());
  EXPECT_EQ(d->describe(), "dds domain 150 (loopback 127.0.0.1)");
  const Entity p = d->createParticipant();
  EXPECT_GT(p, 0);
  ::unsetenv("CYCLONEDDS_URI");
}

TEST(DdsStreamConfig, BadInputIsRefusedWithAClearError) {
  const auto message = [](const DdsOptions& o) {
    try {
      DdsDomain::open(o);
    } catch (const DdsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DdsOptions o;
  o.domain = 233;
  EXPECT_EQ(message(o), "dds: domain id 233 out of range (0 to 232)");
  o.domain = -1;
  EXPECT_EQ(message(o), "dds: domain id -1 out of range (0 to 232)");

  o.domain = test::testDomain(1);
  o.config_file = "/nonexistent/hapticon.xml";
  EXPECT_EQ(message(o), "dds: cannot read the configuration file '/nonexistent/hapticon.xml'");

  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string not_xml = (dir / "hapticon-dds-not-xml.txt").string();
  std::ofstream(not_xml) << "AllowMulticast=false\n";
  o.config_file = not_xml;
  EXPECT_NE(message(o).find("holds no XML"), std::string::npos) << message(o);

  const std::string broken = (dir / "hapticon-dds-broken.xml").string();
  std::ofstream(broken) << "<CycloneDDS><Domain><General><NoSuchElement/></General></Domain>"
                           "</CycloneDDS>";
  o.config_file = broken;
  const std::string m = message(o);
  EXPECT_NE(m.find("dds: creating domain 151 with config " + broken + " failed"), std::string::npos)
      << m;
}

TEST(DdsStreamConfig, AnOpenDomainIsSharedAndAnotherConfigurationForItRefused) {
  DdsOptions o;
  o.domain = test::testDomain(2);
  const auto a = DdsDomain::open(o);
  const auto b = DdsDomain::open(o);
  EXPECT_EQ(a.get(), b.get());

  const std::string file =
      (std::filesystem::temp_directory_path() / "hapticon-dds-other.xml").string();
  std::ofstream(file) << loopbackConfig() << "\n";  // other text, so another configuration
  o.config_file = file;
  try {
    DdsDomain::open(o);
    ADD_FAILURE() << "expected a DdsError";
  } catch (const DdsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "dds: domain 152 is already open in this process with another configuration "
              "(loopback 127.0.0.1)");
  }
}

}  // namespace
}  // namespace hapticon::dds
