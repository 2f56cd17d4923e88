// SPDX-License-Identifier: MIT
// The candump log format: one frame a line, reading and writing whole logs
// (canopen_protocol.hpp).

#include <cinttypes>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device::canopen {

namespace {
constexpr std::uint32_t kCandumpErrFlag = 0x20000000u;  // CAN_ERR_FLAG in candump's 8-digit id

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::string formatCandump(const TimedFrame& tf, const std::string& interface_name) {
  const CanFrame& f = tf.frame;
  char head[64];
  const double t = tf.t < 0 ? 0.0 : tf.t;
  auto sec = static_cast<long long>(t);
  auto usec = static_cast<long long>((t - static_cast<double>(sec)) * 1e6 + 0.5);
  if (usec >= 1000000) {
    ++sec;
    usec -= 1000000;
  }
  std::snprintf(head, sizeof(head), "(%lld.%06lld) ", sec, usec);
  std::string line = head;
  line += interface_name;
  line += ' ';
  char id[16];
  if (f.error()) {
    std::snprintf(id, sizeof(id), "%08" PRIX32, (f.id & 0x1FFFFFFFu) | kCandumpErrFlag);
  } else if (f.extended()) {
    std::snprintf(id, sizeof(id), "%08" PRIX32, f.id & 0x1FFFFFFFu);
  } else {
    std::snprintf(id, sizeof(id), "%03" PRIX32, f.id & 0x7FFu);
  }
  line += id;
  if (f.fd()) {
    line += "##";
    line += "0123456789ABCDEF"[((f.flags & CanFrame::kBrs) != 0) ? 1 : 0];
  } else {
    line += '#';
    if ((f.flags & CanFrame::kRtr) != 0) {
      line += 'R';
      return line;
    }
  }
  for (std::size_t i = 0; i < f.len && i < f.data.size(); ++i) {
    char b[3];
    std::snprintf(b, sizeof(b), "%02X", static_cast<unsigned>(f.data[i]));
    line += b;
  }
  return line;
}

CandumpRecord parseCandumpLine(const std::string& line, std::size_t line_number) {
  auto fail = [&](std::size_t col, const std::string& what) -> void {
    throw CanError("candump log line " + std::to_string(line_number) + ", column " +
                   std::to_string(col + 1) + ": expected " + what);
  };
  CandumpRecord rec;
  std::size_t p = 0;
  if (p >= line.size() || line[p] != '(') fail(p, "'(' starting the timestamp");
  const std::size_t close = line.find(')', p);
  if (close == std::string::npos) fail(p, "')' closing the timestamp");
  try {
    std::size_t used = 0;
    const std::string ts = line.substr(p + 1, close - p - 1);
    rec.frame.t = std::stod(ts, &used);
    if (used != ts.size()) fail(p + 1, "a timestamp in seconds, e.g. (1700000000.123456)");
  } catch (const std::logic_error&) {
    fail(p + 1, "a timestamp in seconds, e.g. (1700000000.123456)");
  }
  p = close + 1;
  if (p >= line.size() || line[p] != ' ') fail(p, "a space after the timestamp");
  ++p;
  const std::size_t sp = line.find(' ', p);
  if (sp == std::string::npos || sp == p) fail(p, "an interface name followed by a space");
  rec.interface_name = line.substr(p, sp - p);
  p = sp + 1;
  const std::size_t hash = line.find('#', p);
  if (hash == std::string::npos) fail(p, "ID#DATA");
  const std::size_t id_len = hash - p;
  if (id_len != 3 && id_len != 8) fail(p, "a 3-digit (standard) or 8-digit (extended) hex id");
  std::uint32_t id = 0;
  for (std::size_t i = p; i < hash; ++i) {
    const int v = hexValue(line[i]);
    if (v < 0) fail(i, "a hex digit in the id");
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  CanFrame& f = rec.frame.frame;
  if (id_len == 8) {
    if ((id & kCandumpErrFlag) != 0) {
      f.flags |= CanFrame::kError;
      f.id = id & 0x1FFFFFFFu;
    } else {
      if (id > 0x1FFFFFFFu) fail(p, "an extended id up to 1FFFFFFF");
      f.flags |= CanFrame::kExtended;
      f.id = id;
    }
  } else {
    if (id > 0x7FF) fail(p, "a standard id up to 7FF");
    f.id = id;
  }
  p = hash + 1;
  std::size_t max_len = 8;
  if (p < line.size() && line[p] == '#') {
    ++p;
    if (p >= line.size() || hexValue(line[p]) < 0) fail(p, "the CAN FD flags digit after ##");
    f.flags |= CanFrame::kFd;
    if ((hexValue(line[p]) & 1) != 0) f.flags |= CanFrame::kBrs;
    ++p;
    max_len = 64;
  } else if (p < line.size() && line[p] == 'R') {
    f.flags |= CanFrame::kRtr;
    ++p;
    if (p < line.size() && hexValue(line[p]) >= 0) {
      const int dlc = hexValue(line[p]);
      if (dlc > 8) fail(p, "a remote frame length 0..8");
      f.len = static_cast<std::uint8_t>(dlc);
      ++p;
    }
    if (p != line.size()) fail(p, "the end of the line after R");
    return rec;
  }
  std::size_t n = 0;
  while (p < line.size()) {
    if (line[p] == '.') {
      ++p;
      continue;
    }
    if (p + 1 >= line.size()) fail(p, "two hex digits per data byte");
    const int hi = hexValue(line[p]);
    const int lo = hexValue(line[p + 1]);
    if (hi < 0 || lo < 0) fail(hi < 0 ? p : p + 1, "a hex digit in the data");
    if (n == max_len) fail(p, "at most " + std::to_string(max_len) + " data bytes");
    f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    p += 2;
  }
  if (f.fd() && !validFdLength(n)) fail(p, "a CAN FD length (0-8, 12, 16, 20, 24, 32, 48, 64)");
  f.len = static_cast<std::uint8_t>(n);
  return rec;
}

std::string exportCandump(const std::vector<TimedFrame>& frames,
                          const std::vector<std::string>& interface_names) {
  std::string out;
  for (const TimedFrame& f : frames) {
    const std::string name =
        f.bus < interface_names.size() ? interface_names[f.bus] : "can" + std::to_string(f.bus);
    out += formatCandump(f, name);
    out += '\n';
  }
  return out;
}

std::vector<TimedFrame> importCandump(const std::string& text,
                                      std::vector<std::string>& interface_names) {
  std::vector<TimedFrame> out;
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    CandumpRecord rec = parseCandumpLine(line, number);
    std::size_t bus = 0;
    while (bus < interface_names.size() && interface_names[bus] != rec.interface_name)
      ++bus;
    if (bus == interface_names.size()) interface_names.push_back(rec.interface_name);
    if (bus > 255)
      throw CanError("candump log line " + std::to_string(number) + ": more than 256 interfaces");
    rec.frame.bus = static_cast<std::uint8_t>(bus);
    out.push_back(rec.frame);
  }
  return out;
}

}  // namespace hapticon::device::canopen
