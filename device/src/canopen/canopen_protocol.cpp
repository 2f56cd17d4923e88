// SPDX-License-Identifier: MIT
#include "hapticon/device/canopen/canopen_protocol.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <unordered_map>

namespace hapticon::device::canopen {

const char* toString(NmtState s) {
  switch (s) {
    case NmtState::BootUp:
      return "boot-up";
    case NmtState::Stopped:
      return "stopped";
    case NmtState::Operational:
      return "operational";
    case NmtState::PreOperational:
      return "pre-operational";
    case NmtState::Unknown:
      return "unknown";
  }
  return "invalid";
}

const char* toString(NmtCommand c) {
  switch (c) {
    case NmtCommand::Start:
      return "start";
    case NmtCommand::Stop:
      return "stop";
    case NmtCommand::PreOperational:
      return "enter pre-operational";
    case NmtCommand::ResetNode:
      return "reset node";
    case NmtCommand::ResetCommunication:
      return "reset communication";
  }
  return "unknown command";
}

const char* sdoAbortText(std::uint32_t code) {
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write-only object";
    case 0x06010002:
      return "attempt to write a read-only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "number and length of mapped objects would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter (value range exceeded)";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored in the present device state";
    default:
      return "unknown abort code";
  }
}

const char* emcyText(std::uint16_t code) {
  switch (code) {
    case 0x0000:
      return "error reset or no error";
    case 0x1000:
      return "generic error";
    case 0x2310:
      return "current: continuous over-current";
    case 0x2320:
      return "current: short circuit or earth leakage";
    case 0x3210:
      return "voltage: DC link over-voltage";
    case 0x3220:
      return "voltage: DC link under-voltage";
    case 0x4210:
      return "temperature: device excess temperature";
    case 0x4310:
      return "temperature: drive excess temperature";
    case 0x5000:
      return "device hardware";
    case 0x8110:
      return "CAN overrun (objects lost)";
    case 0x8120:
      return "CAN in error passive mode";
    case 0x8130:
      return "life guard error or heartbeat error";
    case 0x8140:
      return "recovered from bus-off";
    case 0x8210:
      return "PDO not processed due to length error";
    case 0x8220:
      return "PDO length exceeded";
    case 0x8250:
      return "RPDO timeout";
    default:
      break;
  }
  if ((code & 0xFF00) == 0xFF00) return "vendor-specific error";
  switch (code >> 12) {
    case 0x1:
      return "generic error";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      return "monitoring (communication or control)";
    case 0x9:
      return "external error";
    case 0xF:
      return "additional functions";
    default:
      return "unknown error code";
  }
}

DriveState decodeStatusword(std::uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return DriveState::NotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return DriveState::SwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return DriveState::ReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return DriveState::SwitchedOn;
  if ((sw & 0x6F) == 0x27) return DriveState::OperationEnabled;
  if ((sw & 0x6F) == 0x07) return DriveState::QuickStopActive;
  if ((sw & 0x4F) == 0x0F) return DriveState::FaultReactionActive;
  if ((sw & 0x4F) == 0x08) return DriveState::Fault;
  return DriveState::Unknown;
}

std::uint16_t statuswordFor(DriveState s) {
  constexpr std::uint16_t kRemote = 0x0200;
  switch (s) {
    case DriveState::NotReadyToSwitchOn:
      return kRemote | 0x00;
    case DriveState::SwitchOnDisabled:
      return kRemote | 0x40;
    case DriveState::ReadyToSwitchOn:
      return kRemote | 0x21;
    case DriveState::SwitchedOn:
      return kRemote | 0x23;
    case DriveState::OperationEnabled:
      return kRemote | 0x27;
    case DriveState::QuickStopActive:
      return kRemote | 0x07;
    case DriveState::FaultReactionActive:
      return kRemote | 0x0F;
    case DriveState::Fault:
      return kRemote | 0x08;
    case DriveState::Unknown:
      return 0xFFFF;
  }
  return 0xFFFF;
}

const char* toString(DriveState s) {
  switch (s) {
    case DriveState::NotReadyToSwitchOn:
      return "not ready to switch on";
    case DriveState::SwitchOnDisabled:
      return "switch on disabled";
    case DriveState::ReadyToSwitchOn:
      return "ready to switch on";
    case DriveState::SwitchedOn:
      return "switched on";
    case DriveState::OperationEnabled:
      return "operation enabled";
    case DriveState::QuickStopActive:
      return "quick stop active";
    case DriveState::FaultReactionActive:
      return "fault reaction active";
    case DriveState::Fault:
      return "fault";
    case DriveState::Unknown:
      return "unknown";
  }
  return "invalid";
}

const char* controlwordText(std::uint16_t cw) {
  if ((cw & 0x80) != 0) return "fault reset";
  if ((cw & 0x02) == 0) return "disable voltage";
  if ((cw & 0x04) == 0) return "quick stop";
  if ((cw & 0x0F) == 0x06) return "shutdown";
  if ((cw & 0x0F) == 0x07) return "switch on / disable operation";
  if ((cw & 0x0F) == 0x0F) return "enable operation";
  return "reserved";
}

std::uint8_t sdoDownloadCommand(int bytes) {
  switch (bytes) {
    case 1:
      return 0x2F;
    case 2:
      return 0x2B;
    case 3:
      return 0x27;
    default:
      return 0x23;
  }
}

std::uint8_t sdoUploadReplyCommand(int bytes) {
  return static_cast<std::uint8_t>(sdoDownloadCommand(bytes) + 0x20);
}

int sdoExpeditedSize(std::uint8_t command) {
  // Expedited (e = bit 1) with size indicated (s = bit 0): n = bits 2-3 unused bytes.
  if ((command & 0x03) != 0x03) return 0;
  return 4 - ((command >> 2) & 0x03);
}

const char* toString(Service s) {
  switch (s) {
    case Service::Nmt:
      return "nmt";
    case Service::Sync:
      return "sync";
    case Service::Emcy:
      return "emcy";
    case Service::Tpdo:
      return "tpdo";
    case Service::Rpdo:
      return "rpdo";
    case Service::SdoRequest:
      return "sdo-request";
    case Service::SdoResponse:
      return "sdo-response";
    case Service::Heartbeat:
      return "heartbeat";
    case Service::Error:
      return "error";
    case Service::Other:
      return "other";
  }
  return "other";
}

FrameClass classifyFrame(const CanFrame& f) {
  FrameClass c;
  if (f.error()) {
    c.service = Service::Error;
    return c;
  }
  if (f.extended()) return c;
  const std::uint32_t id = f.id & 0x7FF;
  const std::uint32_t fn = id & 0x780;
  const int node = static_cast<int>(id & 0x7F);
  if (id == kNmt) {
    c.service = Service::Nmt;
    return c;
  }
  if (id == kSync) {
    c.service = Service::Sync;
    return c;
  }
  if (node == 0) return c;
  c.node = node;
  switch (fn) {
    case 0x080:
      c.service = Service::Emcy;
      break;
    case 0x180:
    case 0x280:
    case 0x380:
    case 0x480:
      c.service = Service::Tpdo;
      c.pdo_number = static_cast<int>((fn - 0x180) / 0x100) + 1;
      break;
    case 0x200:
    case 0x300:
    case 0x400:
    case 0x500:
      c.service = Service::Rpdo;
      c.pdo_number = static_cast<int>((fn - 0x200) / 0x100) + 1;
      break;
    case 0x580:
      c.service = Service::SdoResponse;
      break;
    case 0x600:
      c.service = Service::SdoRequest;
      break;
    case 0x700:
      c.service = Service::Heartbeat;
      break;
    default:
      c.node = 0;
      break;
  }
  return c;
}

namespace {

// Appends with snprintf semantics, tracking the position; never overruns.
class Writer {
 public:
  Writer(char* out, std::size_t size) : out_(out), size_(size) {
    if (size_ > 0) out_[0] = '\0';
  }
  template <typename... Args>
  void put(const char* fmt, Args... args) {
    if (pos_ + 1 >= size_) return;
    const int n = std::snprintf(out_ + pos_, size_ - pos_, fmt, args...);
    if (n < 0) return;
    pos_ = std::min(size_ - 1, pos_ + static_cast<std::size_t>(n));
  }
  void put(const char* text) { put("%s", text); }
  std::size_t size() const { return pos_; }

 private:
  char* out_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

void describeSdo(Writer& w, const CanFrame& f, bool request, int node) {
  if (f.len < 8) {
    w.put("SDO %s node %d: malformed (%u bytes, expected 8)", request ? "request" : "response",
          node, static_cast<unsigned>(f.len));
    return;
  }
  const std::uint8_t cmd = f.data[0];
  const unsigned index = le16(&f.data[1]);
  const unsigned sub = f.data[3];
  const std::uint32_t value = le32(&f.data[4]);
  if (cmd == kSdoAbort) {
    w.put("SDO abort node %d 0x%04X:%02X code 0x%08" PRIX32 " %s", node, index, sub, value,
          sdoAbortText(value));
    return;
  }
  const unsigned ccs = cmd >> 5;
  if (request) {
    if (ccs == 1) {
      const int n = sdoExpeditedSize(cmd);
      if (n > 0) {
        const std::uint32_t mask = n == 4 ? 0xFFFFFFFFu : ((1u << (8 * n)) - 1u);
        w.put("SDO write node %d 0x%04X:%02X = %" PRIu32 " (0x%" PRIX32 ", %d bytes)", node, index,
              sub, value & mask, value & mask, n);
      } else {
        w.put("SDO write node %d 0x%04X:%02X (segmented initiate)", node, index, sub);
      }
    } else if (ccs == 2) {
      w.put("SDO read node %d 0x%04X:%02X", node, index, sub);
    } else {
      w.put("SDO request node %d command 0x%02X", node, static_cast<unsigned>(cmd));
    }
    return;
  }
  const unsigned scs = cmd >> 5;
  if (scs == 3) {
    w.put("SDO write ok node %d 0x%04X:%02X", node, index, sub);
  } else if (scs == 2) {
    const int n = sdoExpeditedSize(cmd);
    if (n > 0) {
      const std::uint32_t mask = n == 4 ? 0xFFFFFFFFu : ((1u << (8 * n)) - 1u);
      w.put("SDO read reply node %d 0x%04X:%02X = %" PRIu32 " (0x%" PRIX32 ", %d bytes)", node,
            index, sub, value & mask, value & mask, n);
    } else {
      w.put("SDO read reply node %d 0x%04X:%02X (segmented)", node, index, sub);
    }
  } else {
    w.put("SDO response node %d command 0x%02X", node, static_cast<unsigned>(cmd));
  }
}

}  // namespace

std::size_t decodeFrame(const CanFrame& f, char* out, std::size_t size) {
  Writer w(out, size);
  const FrameClass c = classifyFrame(f);
  const std::size_t len = std::min<std::size_t>(f.len, f.data.size());
  switch (c.service) {
    case Service::Error: {
      w.put("error frame:");
      if ((f.id & 0x040) != 0) w.put(" bus-off");
      if ((f.id & 0x004) != 0) {
        w.put(" controller");
        if (len > 1) {
          const std::uint8_t b = f.data[1];
          if ((b & 0x30) != 0) w.put(" error-passive");
          if ((b & 0x0C) != 0) w.put(" warning");
          if ((b & 0x03) != 0) w.put(" overflow");
        }
      }
      if ((f.id & 0x001) != 0) w.put(" tx-timeout");
      if ((f.id & 0x020) != 0) w.put(" no-ack");
      if ((f.id & 0x080) != 0) w.put(" bus-error");
      if ((f.id & 0x100) != 0) w.put(" restarted");
      break;
    }
    case Service::Nmt:
      if (len < 2) {
        w.put("NMT: malformed (%u bytes, expected 2)", static_cast<unsigned>(f.len));
      } else {
        const auto cmd = static_cast<NmtCommand>(f.data[0]);
        const char* text = toString(cmd);
        if (f.data[1] == 0) {
          w.put("NMT %s all nodes", text);
        } else {
          w.put("NMT %s node %u", text, static_cast<unsigned>(f.data[1]));
        }
      }
      break;
    case Service::Sync:
      if (len == 0) {
        w.put("SYNC");
      } else {
        w.put("SYNC counter %u", static_cast<unsigned>(f.data[0]));
      }
      break;
    case Service::Emcy:
      if (len < 2) {
        w.put("EMCY node %d: malformed (%u bytes, expected 8)", c.node,
              static_cast<unsigned>(f.len));
      } else {
        const std::uint16_t code = le16(f.data.data());
        w.put("EMCY node %d 0x%04X %s", c.node, static_cast<unsigned>(code), emcyText(code));
        if (len > 2) w.put(", register 0x%02X", static_cast<unsigned>(f.data[2]));
      }
      break;
    case Service::Tpdo:
      w.put("TPDO%d node %d", c.pdo_number, c.node);
      if (c.pdo_number == 1 && len == 6) {
        const auto pos = static_cast<std::int32_t>(le32(f.data.data()));
        const std::uint16_t sw = le16(&f.data[4]);
        w.put(": position %" PRId32 " inc, statusword 0x%04X (%s)", pos, static_cast<unsigned>(sw),
              toString(decodeStatusword(sw)));
      } else if (c.pdo_number == 1 && len == 4) {
        w.put(": position %" PRId32 " inc", static_cast<std::int32_t>(le32(f.data.data())));
      } else if (c.pdo_number == 2 && len == 2) {
        const std::uint16_t sw = le16(f.data.data());
        w.put(": statusword 0x%04X (%s)", static_cast<unsigned>(sw),
              toString(decodeStatusword(sw)));
      } else {
        w.put(": %u bytes", static_cast<unsigned>(f.len));
      }
      break;
    case Service::Rpdo:
      w.put("RPDO%d node %d", c.pdo_number, c.node);
      if (c.pdo_number == 1 && len == 4) {
        const auto tq = static_cast<std::int16_t>(le16(f.data.data()));
        const std::uint16_t cw = le16(&f.data[2]);
        w.put(": target torque %d permille, controlword 0x%04X (%s)", static_cast<int>(tq),
              static_cast<unsigned>(cw), controlwordText(cw));
      } else if (c.pdo_number == 1 && len == 2) {
        w.put(": target torque %d permille",
              static_cast<int>(static_cast<std::int16_t>(le16(f.data.data()))));
      } else if (c.pdo_number == 2 && len == 2) {
        const std::uint16_t cw = le16(f.data.data());
        w.put(": controlword 0x%04X (%s)", static_cast<unsigned>(cw), controlwordText(cw));
      } else {
        w.put(": %u bytes", static_cast<unsigned>(f.len));
      }
      break;
    case Service::SdoRequest:
      describeSdo(w, f, true, c.node);
      break;
    case Service::SdoResponse:
      describeSdo(w, f, false, c.node);
      break;
    case Service::Heartbeat:
      if (len < 1) {
        w.put("heartbeat node %d: malformed (no data)", c.node);
      } else {
        const auto s = static_cast<NmtState>(f.data[0] & 0x7F);
        w.put(s == NmtState::BootUp ? "boot-up node %d" : "heartbeat node %d %s", c.node,
              toString(s));
      }
      break;
    case Service::Other:
      w.put("%s id 0x%" PRIX32 " (%u bytes)", f.extended() ? "extended" : "frame", f.id,
            static_cast<unsigned>(f.len));
      break;
  }
  return w.size();
}

std::string decodeFrame(const CanFrame& f) {
  char buf[160];
  const std::size_t n = decodeFrame(f, buf, sizeof(buf));
  return std::string(buf, n);
}

// ---------------------------------------------------------------------------------------------
// candump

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
