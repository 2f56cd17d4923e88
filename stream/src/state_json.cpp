// SPDX-License-Identifier: MIT
// The JSON state packet: written by hand into a fixed buffer (no allocation on the streamer's
// per-packet path), read back with nlohmann::json (receivers only).
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "hapticon/stream/state_packet.hpp"
#include "wire_detail.hpp"

namespace hapticon::stream {

namespace {

// Appends to a fixed buffer; the longest packet is far below its capacity (tests/stream).
class Writer {
 public:
  explicit Writer(JsonBuffer& b) : begin_(b.data()), p_(b.data()), end_(b.data() + b.size()) {}
  void raw(const char* s) {
    const std::size_t n = std::strlen(s);
    if (static_cast<std::size_t>(end_ - p_) < n) return;
    std::memcpy(p_, s, n);
    p_ += n;
  }
  void key(const char* k) {
    raw("\"");
    raw(k);
    raw("\":");
  }
  void number(double v) {
    if (!std::isfinite(v)) {
      raw("null");  // JSON has no NaN or infinity
      return;
    }
    const auto r = std::to_chars(p_, end_, v);
    if (r.ec == std::errc()) p_ = r.ptr;
  }
  void integer(std::uint64_t v) {
    const auto r = std::to_chars(p_, end_, v);
    if (r.ec == std::errc()) p_ = r.ptr;
  }
  template <std::size_t N>
  void array(const std::array<double, N>& v) {
    raw("[");
    for (std::size_t i = 0; i < N; ++i) {
      if (i) raw(",");
      number(v[i]);
    }
    raw("]");
  }
  void boolean(bool b) { raw(b ? "true" : "false"); }
  void passivity(const PassivityPacket& x) {
    raw("{");
    key("observing");
    boolean(x.observing);
    raw(",");
    key("enabled");
    boolean(x.enabled);
    raw(",");
    key("active");
    boolean(x.active);
    raw(",");
    key("energy");
    number(x.energy);
    raw(",");
    key("energy_axes");
    array(x.energy_axes);
    raw(",");
    key("dissipated");
    number(x.dissipated);
    raw(",");
    key("power");
    number(x.power);
    raw(",");
    key("damping");
    array(x.damping);
    raw("}");
  }
  std::size_t size() const { return static_cast<std::size_t>(p_ - begin_); }

 private:
  char* begin_;
  char* p_;
  char* end_;
};

using nlohmann::json;

DecodeResult getNumber(const json& o, const char* key, const char* detail, double& out) {
  const auto it = o.find(key);
  if (it == o.end()) return {DecodeError::MissingField, detail};
  if (it->is_null()) {
    out = std::numeric_limits<double>::quiet_NaN();
  } else if (it->is_number()) {
    out = it->get<double>();
  } else {
    return {DecodeError::WrongType, detail};
  }
  return {};
}

DecodeResult getUnsigned(const json& o, const char* key, std::uint64_t max, std::uint64_t& out) {
  const auto it = o.find(key);
  if (it == o.end()) return {DecodeError::MissingField, key};
  if (it->is_number_unsigned()) {
    out = it->get<std::uint64_t>();
  } else if (it->is_number_integer()) {
    return {DecodeError::BadValue, key};  // negative
  } else {
    return {DecodeError::WrongType, key};
  }
  if (out > max) return {DecodeError::BadValue, key};
  return {};
}

template <std::size_t N>
DecodeResult getArray(const json& o, const char* key, const char* detail,
                      std::array<double, N>& out) {
  const auto it = o.find(key);
  if (it == o.end()) return {DecodeError::MissingField, detail};
  if (!it->is_array()) return {DecodeError::WrongType, detail};
  if (it->size() != N) return {DecodeError::WrongLength, detail};
  for (std::size_t i = 0; i < N; ++i) {
    const json& e = (*it)[i];
    if (e.is_null()) {
      out[i] = std::numeric_limits<double>::quiet_NaN();
    } else if (e.is_number()) {
      out[i] = e.get<double>();
    } else {
      return {DecodeError::WrongType, detail};
    }
  }
  return {};
}

DecodeResult getObject(const json& o, const char* key, const json*& out) {
  const auto it = o.find(key);
  if (it == o.end()) return {DecodeError::MissingField, key};
  if (!it->is_object()) return {DecodeError::WrongType, key};
  out = &*it;
  return {};
}

DecodeResult getBool(const json& o, const char* key, const char* detail, bool& out) {
  const auto it = o.find(key);
  if (it == o.end()) return {DecodeError::MissingField, detail};
  if (!it->is_boolean()) return {DecodeError::WrongType, detail};
  out = it->get<bool>();
  return {};
}

// One path of the optional "passivity" object; `at` names its fields ("passivity.external").
DecodeResult getPassivity(const json& o, const char* key, const std::array<const char*, 8>& at,
                          PassivityPacket& out) {
  const json* x = nullptr;
  DecodeResult r;
  if (r = getObject(o, key, x); !r.ok()) return {r.error, at[0]};
  if (r = getBool(*x, "observing", at[0], out.observing); !r.ok()) return r;
  if (r = getBool(*x, "enabled", at[1], out.enabled); !r.ok()) return r;
  if (r = getBool(*x, "active", at[2], out.active); !r.ok()) return r;
  if (r = getNumber(*x, "energy", at[3], out.energy); !r.ok()) return r;
  if (r = getArray(*x, "energy_axes", at[4], out.energy_axes); !r.ok()) return r;
  if (r = getNumber(*x, "dissipated", at[5], out.dissipated); !r.ok()) return r;
  if (r = getNumber(*x, "power", at[6], out.power); !r.ok()) return r;
  return getArray(*x, "damping", at[7], out.damping);
}

}  // namespace

std::size_t encodeJson(const StatePacket& p, JsonBuffer& out) {
  Writer w(out);
  w.raw("{");
  w.key("t");
  w.number(p.t);
  w.raw(",");
  w.key("seq");
  w.integer(p.seq);
  w.raw(",");
  w.key("state");
  w.integer(p.state);
  w.raw(",");
  w.key("valid");
  w.raw(p.valid() ? "true" : "false");
  w.raw(",");
  w.key("q");
  w.array(p.q);
  w.raw(",");
  w.key("qd");
  w.array(p.qd);
  w.raw(",");
  w.key("qdd");
  w.array(p.qdd);
  w.raw(",");
  w.key("handle");
  w.raw("{");
  w.key("position");
  w.array(p.position);
  w.raw(",");
  w.key("quaternion");
  w.array(p.quaternion);
  w.raw(",");
  w.key("velocity");
  w.array(p.velocity);
  w.raw(",");
  w.key("angular_velocity");
  w.array(p.angular_velocity);
  w.raw(",");
  w.key("acceleration");
  w.array(p.acceleration);
  w.raw("},");
  w.key("gripper");
  w.raw("{");
  w.key("angle");
  w.number(p.gripper_angle);
  w.raw(",");
  w.key("rate");
  w.number(p.gripper_rate);
  w.raw("},");
  w.key("wrench_applied");
  w.array(p.wrench_applied);
  w.raw(",");
  w.key("passivity");
  w.raw("{");
  w.key("environment");
  w.passivity(p.passivity_environment);
  w.raw(",");
  w.key("external");
  w.passivity(p.passivity_external);
  w.raw("},");
  w.key("cycle");
  w.integer(p.cycle);
  w.raw(",");
  w.key("t_mono");
  w.number(p.t_mono);
  w.raw(",");
  w.key("fault");
  w.integer(p.fault);
  w.raw(",");
  w.key("flags");
  w.integer(p.flags);
  w.raw(",");
  w.key("version");
  w.integer(kStatePacketVersion);
  w.raw("}");
  return w.size();
}

DecodeResult decodeJson(std::string_view text, StatePacket& out) {
  if (text.size() > kMaxJsonPacketSize) return {DecodeError::Oversized, "longer than 4096 bytes"};
  json doc;
  if (const DecodeResult r = detail::parseJsonDatagram(text, doc); !r.ok()) return r;
  if (!doc.is_object()) return {DecodeError::NotJson, "not a JSON object"};

  std::uint64_t version = 0;
  if (DecodeResult r = getUnsigned(doc, "version", 0xFFFF, version); !r.ok()) return r;
  if (version != kStatePacketVersion) return {DecodeError::WrongVersion, "version"};

  StatePacket p;
  std::uint64_t v = 0;
  DecodeResult r;
  if (r = getUnsigned(doc, "seq", std::numeric_limits<std::uint64_t>::max(), p.seq); !r.ok())
    return r;
  if (r = getUnsigned(doc, "cycle", std::numeric_limits<std::uint64_t>::max(), p.cycle); !r.ok())
    return r;
  if (r = getUnsigned(doc, "state", static_cast<std::uint8_t>(core::DeviceState::Fault), v);
      !r.ok())
    return r;
  p.state = static_cast<std::uint8_t>(v);
  if (r = getUnsigned(doc, "fault", 0xFF, v); !r.ok()) return r;
  p.fault = static_cast<std::uint8_t>(v);
  if (r = getUnsigned(doc, "flags", kKnownFlags, v); !r.ok()) return r;
  if ((v & ~std::uint64_t{kKnownFlags}) != 0) return {DecodeError::BadValue, "flags"};
  p.flags = static_cast<std::uint16_t>(v);
  const auto valid = doc.find("valid");
  if (valid == doc.end()) return {DecodeError::MissingField, "valid"};
  if (!valid->is_boolean()) return {DecodeError::WrongType, "valid"};
  if (valid->get<bool>() != p.valid()) {
    return {DecodeError::BadValue, "valid disagrees with flags bit 0"};
  }
  if (r = getNumber(doc, "t", "t", p.t); !r.ok()) return r;
  if (r = getNumber(doc, "t_mono", "t_mono", p.t_mono); !r.ok()) return r;
  if (r = getArray(doc, "q", "q", p.q); !r.ok()) return r;
  if (r = getArray(doc, "qd", "qd", p.qd); !r.ok()) return r;
  if (r = getArray(doc, "qdd", "qdd", p.qdd); !r.ok()) return r;
  if (r = getArray(doc, "wrench_applied", "wrench_applied", p.wrench_applied); !r.ok()) return r;

  const json* handle = nullptr;
  if (r = getObject(doc, "handle", handle); !r.ok()) return r;
  if (r = getArray(*handle, "position", "handle.position", p.position); !r.ok()) return r;
  if (r = getArray(*handle, "quaternion", "handle.quaternion", p.quaternion); !r.ok()) return r;
  if (r = getArray(*handle, "velocity", "handle.velocity", p.velocity); !r.ok()) return r;
  if (r = getArray(*handle, "angular_velocity", "handle.angular_velocity", p.angular_velocity);
      !r.ok())
    return r;
  if (r = getArray(*handle, "acceleration", "handle.acceleration", p.acceleration); !r.ok())
    return r;

  const json* gripper = nullptr;
  if (r = getObject(doc, "gripper", gripper); !r.ok()) return r;
  if (r = getNumber(*gripper, "angle", "gripper.angle", p.gripper_angle); !r.ok()) return r;
  if (r = getNumber(*gripper, "rate", "gripper.rate", p.gripper_rate); !r.ok()) return r;
  // Optional: a sender from before the passivity observers has no "passivity" key.
  if (doc.contains("passivity")) {
    const json* pass = nullptr;
    if (r = getObject(doc, "passivity", pass); !r.ok()) return r;
    if (r = getPassivity(*pass, "environment",
                         {"passivity.environment", "passivity.environment.enabled",
                          "passivity.environment.active", "passivity.environment.energy",
                          "passivity.environment.energy_axes", "passivity.environment.dissipated",
                          "passivity.environment.power", "passivity.environment.damping"},
                         p.passivity_environment);
        !r.ok())
      return r;
    if (r = getPassivity(*pass, "external",
                         {"passivity.external", "passivity.external.enabled",
                          "passivity.external.active", "passivity.external.energy",
                          "passivity.external.energy_axes", "passivity.external.dissipated",
                          "passivity.external.power", "passivity.external.damping"},
                         p.passivity_external);
        !r.ok())
      return r;
  }
  out = p;
  return {};
}

}  // namespace hapticon::stream
