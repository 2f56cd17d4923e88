// SPDX-License-Identifier: MIT
// decodeFrame(): the human meaning of a frame for the CAN monitor. Writes into the caller's
// buffer and never allocates (canopen_protocol.hpp).

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <string>

#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device::canopen {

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

}  // namespace hapticon::device::canopen
