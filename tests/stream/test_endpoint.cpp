// SPDX-License-Identifier: MIT
// Stream endpoints: the FORMAT:HOST:PORT syntax, its errors, and the loopback rule.

#include <gtest/gtest.h>

#include <string>

#include "hapticon/stream/endpoint.hpp"

namespace hapticon::stream {
namespace {

std::string errorOf(const std::string& spec, bool allow_remote = false) {
  try {
    parseEndpoint(spec, allow_remote);
  } catch (const EndpointError& e) {
    return e.what();
  }
  return "";
}

TEST(Endpoint, ParsesFormatHostAndPort) {
  const Endpoint j = parseEndpoint("json:127.0.0.1:9870");
  EXPECT_EQ(j.format, StreamFormat::Json);
  EXPECT_EQ(j.host, "127.0.0.1");
  EXPECT_EQ(j.address, 0x7F000001u);
  EXPECT_EQ(j.port, 9870);
  EXPECT_TRUE(j.loopback);
  EXPECT_EQ(j.toString(), "json:127.0.0.1:9870");

  const Endpoint b = parseEndpoint("bin:localhost:1");
  EXPECT_EQ(b.format, StreamFormat::Binary);
  EXPECT_EQ(b.address, 0x7F000001u);
  EXPECT_EQ(b.port, 1);
  EXPECT_EQ(b.toString(), "bin:localhost:1");

  // The whole of 127.0.0.0/8 is loopback.
  const Endpoint other = parseEndpoint("bin:127.1.2.3:65535");
  EXPECT_EQ(other.address, 0x7F010203u);
  EXPECT_TRUE(other.loopback);
  EXPECT_EQ(other.port, 65535);
}

TEST(Endpoint, RefusesARemoteAddressUnlessAllowed) {
  const std::string e = errorOf("json:192.168.1.20:9870");
  EXPECT_NE(e.find("192.168.1.20 is not a loopback address"), std::string::npos) << e;
  EXPECT_NE(e.find("--allow-remote"), std::string::npos) << e;
  EXPECT_NE(errorOf("json:0.0.0.0:9870").find("not a loopback"), std::string::npos);
  EXPECT_NE(errorOf("json:128.0.0.1:9870").find("not a loopback"), std::string::npos);

  const Endpoint r = parseEndpoint("json:192.168.1.20:9870", true);
  EXPECT_FALSE(r.loopback);
  EXPECT_EQ(r.address, 0xC0A80114u);
  EXPECT_FALSE(isLoopback(0x7E000001u));
  EXPECT_TRUE(isLoopback(0x7FFFFFFFu));
}

TEST(Endpoint, MalformedSpecsNameTheirFault) {
  const auto expect = [](const std::string& spec, const std::string& part) {
    const std::string e = errorOf(spec);
    EXPECT_NE(e.find("'" + spec + "'"), std::string::npos) << spec << ": " << e;
    EXPECT_NE(e.find(part), std::string::npos) << spec << ": " << e;
    EXPECT_NE(e.find("expected FORMAT:HOST:PORT"), std::string::npos) << e;
  };
  expect("", "missing ':'");
  expect("json", "missing ':'");
  expect("json:9870", "missing ':'");
  expect("xml:127.0.0.1:9870", "unknown format 'xml'");
  expect("JSON:127.0.0.1:9870", "unknown format 'JSON'");
  expect("json::9870", "empty host");
  expect("json:example.org:9870", "host 'example.org' is not an IPv4 address");
  expect("json:127.1:9870", "host '127.1' is not an IPv4 address");
  expect("json:127.0.0.256:9870", "is not an IPv4 address");
  expect("json:::1:9870", "is not an IPv4 address");
  expect("json:127.0.0.1:", "port ''");
  expect("json:127.0.0.1:0", "port '0'");
  expect("json:127.0.0.1:65536", "port '65536'");
  expect("json:127.0.0.1:-1", "port '-1'");
  expect("json:127.0.0.1:98x", "port '98x'");
  expect("json:127.0.0.1: 80", "port ' 80'");
}

}  // namespace
}  // namespace hapticon::stream
