// SPDX-License-Identifier: MIT
#include "hapticon/device/canopen/can_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "hapticon/core/model/types.hpp"
#include "hapticon/core/util/json_input.hpp"

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

namespace hapticon::device {

using Json = nlohmann::json;

const char* toString(PdoObject o) {
  switch (o) {
    case PdoObject::PositionActual:
      return "position_actual";
    case PdoObject::Statusword:
      return "statusword";
    case PdoObject::TorqueActual:
      return "torque_actual";
    case PdoObject::VelocityActual:
      return "velocity_actual";
    case PdoObject::TargetTorque:
      return "target_torque";
    case PdoObject::Controlword:
      return "controlword";
  }
  return "unknown";
}

std::uint16_t objectIndex(PdoObject o) {
  switch (o) {
    case PdoObject::PositionActual:
      return 0x6064;
    case PdoObject::Statusword:
      return 0x6041;
    case PdoObject::TorqueActual:
      return 0x6077;
    case PdoObject::VelocityActual:
      return 0x606C;
    case PdoObject::TargetTorque:
      return 0x6071;
    case PdoObject::Controlword:
      return 0x6040;
  }
  return 0;
}

int objectBits(PdoObject o) {
  return (o == PdoObject::PositionActual || o == PdoObject::VelocityActual) ? 32 : 16;
}

bool isTpdoObject(PdoObject o) {
  return o != PdoObject::TargetTorque && o != PdoObject::Controlword;
}

int PdoSpec::bytes() const {
  int b = 0;
  for (PdoObject o : objects)
    b += objectBits(o) / 8;
  return b;
}

double DriveMapping::toRadians(std::int32_t inc) const {
  return static_cast<double>(direction) *
         (static_cast<double>(inc) - static_cast<double>(zero_offset)) * kTwoPi /
         static_cast<double>(increments_per_revolution);
}

std::int32_t DriveMapping::toIncrements(double q) const {
  const double v =
      static_cast<double>(direction) * q * static_cast<double>(increments_per_revolution) / kTwoPi +
      static_cast<double>(zero_offset);
  if (!(v > std::numeric_limits<std::int32_t>::min()))
    return std::numeric_limits<std::int32_t>::min();
  if (!(v < std::numeric_limits<std::int32_t>::max()))
    return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::llround(v));
}

std::int16_t DriveMapping::toPermille(double tau) const {
  const double v = static_cast<double>(direction) * 1000.0 * tau / rated_torque;
  if (!std::isfinite(v)) return 0;
  return static_cast<std::int16_t>(
      std::clamp<long long>(std::llround(std::clamp(v, -40000.0, 40000.0)), -32768, 32767));
}

double DriveMapping::fromPermille(std::int16_t pm) const {
  return static_cast<double>(direction) * static_cast<double>(pm) * rated_torque / 1000.0;
}

int CanopenMapping::driveCount() const {
  int n = 0;
  for (const auto& b : buses)
    n += static_cast<int>(b.drives.size());
  return n;
}

namespace {

std::string describe(const Json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

class Parser {
 public:
  explicit Parser(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw core::DeviceModelError(origin_, "/can" + field, what);
  }
  [[noreturn]] void expected(const std::string& field, const std::string& what,
                             const Json& got) const {
    fail(field, "expected " + what + ", got " + describe(got));
  }

  void keys(const Json& obj, const std::string& field, const std::set<std::string>& allowed) const {
    if (!obj.is_object()) expected(field, "an object", obj);
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (allowed.count(it.key()) == 0) {
        std::string list;
        for (const auto& k : allowed)
          list += (list.empty() ? "" : ", ") + k;
        fail(field + "/" + it.key(), "unknown field (expected one of: " + list + ")");
      }
    }
  }

  const Json& required(const Json& obj, const std::string& field, const std::string& key) const {
    auto it = obj.find(key);
    if (it == obj.end()) fail(field + "/" + key, "missing (required)");
    return *it;
  }

  long long integer(const Json& obj, const std::string& field, const std::string& key, long long lo,
                    long long hi, const std::string& unit, bool has_default = false,
                    long long def = 0) const {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (has_default) return def;
      fail(field + "/" + key, "missing (required)");
    }
    const std::string range =
        "an integer " + std::to_string(lo) + " to " + std::to_string(hi) + unit;
    if (!it->is_number_integer()) {
      if (it->is_number_float()) {
        const double d = it->get<double>();
        if (std::floor(d) == d && d >= static_cast<double>(lo) && d <= static_cast<double>(hi))
          return static_cast<long long>(d);
      }
      expected(field + "/" + key, range, *it);
    }
    const long long v = it->get<long long>();
    if (v < lo || v > hi) expected(field + "/" + key, range, *it);
    return v;
  }

  double positive(const Json& obj, const std::string& field, const std::string& key,
                  const std::string& unit) const {
    const Json& v = required(obj, field, key);
    if (!v.is_number() || !(v.get<double>() > 0.0) || !std::isfinite(v.get<double>())) {
      expected(field + "/" + key, "a positive number " + unit, v);
    }
    return v.get<double>();
  }

 private:
  std::string origin_;
};

PdoObject parseObject(const Parser& p, const Json& v, const std::string& field) {
  static const std::pair<const char*, PdoObject> kNames[] = {
      {"position_actual", PdoObject::PositionActual},
      {"statusword", PdoObject::Statusword},
      {"torque_actual", PdoObject::TorqueActual},
      {"velocity_actual", PdoObject::VelocityActual},
      {"target_torque", PdoObject::TargetTorque},
      {"controlword", PdoObject::Controlword}};
  if (v.is_string()) {
    for (const auto& [name, o] : kNames) {
      if (v.get<std::string>() == name) return o;
    }
  }
  p.expected(field,
             "one of position_actual, statusword, torque_actual, velocity_actual, target_torque, "
             "controlword",
             v);
}

std::vector<PdoSpec> parsePdos(const Parser& p, const Json& arr, const std::string& field,
                               bool tpdo) {
  if (!arr.is_array() || arr.empty()) p.expected(field, "a non-empty array of PDOs", arr);
  std::vector<PdoSpec> out;
  std::set<int> numbers;
  std::set<PdoObject> seen;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string f = field + "/" + std::to_string(i);
    const Json& e = arr[i];
    p.keys(e, f, {"number", "transmission", "objects"});
    PdoSpec spec;
    spec.number = static_cast<int>(p.integer(e, f, "number", 1, 4, ""));
    if (!numbers.insert(spec.number).second) {
      p.fail(f + "/number", "PDO number " + std::to_string(spec.number) + " used twice");
    }
    const Json& tr = p.required(e, f, "transmission");
    if (tr == "sync") {
      spec.sync = true;
    } else if (tr == "event") {
      spec.sync = false;
    } else {
      p.expected(f + "/transmission", "\"sync\" or \"event\"", tr);
    }
    const Json& objs = p.required(e, f, "objects");
    if (!objs.is_array() || objs.empty()) p.expected(f + "/objects", "a non-empty array", objs);
    for (std::size_t k = 0; k < objs.size(); ++k) {
      const std::string of = f + "/objects/" + std::to_string(k);
      const PdoObject o = parseObject(p, objs[k], of);
      if (isTpdoObject(o) != tpdo) {
        p.fail(of, std::string("expected an object a drive ") +
                       (tpdo ? "sends (TPDO)" : "receives (RPDO)") + ", got " + toString(o));
      }
      if (!seen.insert(o).second) p.fail(of, std::string(toString(o)) + " mapped twice");
      spec.objects.push_back(o);
    }
    if (spec.bytes() > 64)
      p.fail(f + "/objects", "expected at most 64 bytes, got " + std::to_string(spec.bytes()));
    out.push_back(spec);
  }
  return out;
}

const PdoSpec* findObject(const std::vector<PdoSpec>& pdos, PdoObject o) {
  for (const auto& s : pdos) {
    if (std::find(s.objects.begin(), s.objects.end(), o) != s.objects.end()) return &s;
  }
  return nullptr;
}

}  // namespace

CanopenMapping parseCanMapping(const std::string& json_text, const std::string& origin) {
  const Parser p(origin);
  Json doc;
  try {
    doc = core::parseJsonInput(json_text);
  } catch (const core::JsonInputError& e) {
    p.fail("", e.what());
  }
  p.keys(doc, "",
         {"load_limit_percent", "heartbeat_producer_ms", "heartbeat_timeout_ms", "sdo_timeout_ms",
          "pdos", "buses"});
  CanopenMapping m;
  if (doc.contains("load_limit_percent")) {
    const Json& v = doc["load_limit_percent"];
    if (!v.is_number() || !(v.get<double>() > 0.0 && v.get<double>() <= 100.0)) {
      p.expected("/load_limit_percent", "a number in (0, 100] [%]", v);
    }
    m.load_limit = v.get<double>() / 100.0;
  }
  m.heartbeat_producer_ms =
      static_cast<int>(p.integer(doc, "", "heartbeat_producer_ms", 1, 65535, " [ms]", true, 10));
  m.heartbeat_timeout_ms =
      static_cast<int>(p.integer(doc, "", "heartbeat_timeout_ms", 1, 65535, " [ms]", true, 50));
  if (m.heartbeat_timeout_ms <= m.heartbeat_producer_ms) {
    p.fail("/heartbeat_timeout_ms", "expected more than heartbeat_producer_ms (" +
                                        std::to_string(m.heartbeat_producer_ms) + " ms), got " +
                                        std::to_string(m.heartbeat_timeout_ms));
  }
  m.sdo_timeout_ms =
      static_cast<int>(p.integer(doc, "", "sdo_timeout_ms", 1, 10000, " [ms]", true, 100));

  const Json& pdos = p.required(doc, "", "pdos");
  p.keys(pdos, "/pdos", {"tpdo", "rpdo"});
  m.tpdos = parsePdos(p, p.required(pdos, "/pdos", "tpdo"), "/pdos/tpdo", true);
  m.rpdos = parsePdos(p, p.required(pdos, "/pdos", "rpdo"), "/pdos/rpdo", false);
  const PdoSpec* pos = findObject(m.tpdos, PdoObject::PositionActual);
  if (pos == nullptr || !pos->sync) p.fail("/pdos/tpdo", "expected position_actual in a sync TPDO");
  if (findObject(m.tpdos, PdoObject::Statusword) == nullptr) {
    p.fail("/pdos/tpdo", "expected statusword in a TPDO (sync or event)");
  }
  const PdoSpec* tq = findObject(m.rpdos, PdoObject::TargetTorque);
  if (tq == nullptr || !tq->sync) p.fail("/pdos/rpdo", "expected target_torque in a sync RPDO");
  if (findObject(m.rpdos, PdoObject::Controlword) == nullptr) {
    p.fail("/pdos/rpdo", "expected controlword in an RPDO (sync or event)");
  }

  const Json& buses = p.required(doc, "", "buses");
  if (!buses.is_array() || buses.empty()) p.expected("/buses", "a non-empty array of buses", buses);
  std::vector<int> joint_seen(core::kAllJoints, 0);
  std::set<std::string> interfaces;
  for (std::size_t b = 0; b < buses.size(); ++b) {
    const std::string bf = "/buses/" + std::to_string(b);
    const Json& bj = buses[b];
    p.keys(bj, bf, {"interface", "bitrate", "data_bitrate", "drives"});
    BusMapping bus;
    const Json& name = p.required(bj, bf, "interface");
    if (!name.is_string() || name.get<std::string>().empty()) {
      p.expected(bf + "/interface", "an interface name (e.g. \"can0\") or \"unix:PATH\"", name);
    }
    bus.interface_name = name.get<std::string>();
    if (!interfaces.insert(bus.interface_name).second) {
      p.fail(bf + "/interface", "interface " + bus.interface_name + " used by two buses");
    }
    bus.bitrate = static_cast<int>(p.integer(bj, bf, "bitrate", 10000, 1000000, " [bit/s]"));
    bus.data_bitrate =
        static_cast<int>(p.integer(bj, bf, "data_bitrate", 0, 12000000, " [bit/s]", true, 0));
    if (bus.data_bitrate != 0 && bus.data_bitrate < bus.bitrate) {
      p.fail(bf + "/data_bitrate", "expected 0 (classic CAN) or at least the bitrate (" +
                                       std::to_string(bus.bitrate) + "), got " +
                                       std::to_string(bus.data_bitrate));
    }
    const Json& drives = p.required(bj, bf, "drives");
    if (!drives.is_array() || drives.empty())
      p.expected(bf + "/drives", "a non-empty array of drives", drives);
    std::set<int> nodes;
    for (std::size_t d = 0; d < drives.size(); ++d) {
      const std::string df = bf + "/drives/" + std::to_string(d);
      const Json& dj = drives[d];
      p.keys(dj, df,
             {"joint", "node_id", "increments_per_revolution", "zero_offset", "direction",
              "rated_torque"});
      DriveMapping dr;
      dr.joint = static_cast<int>(p.integer(dj, df, "joint", 1, core::kAllJoints, " (q1..q7)")) - 1;
      if (joint_seen[static_cast<std::size_t>(dr.joint)]++ != 0) {
        p.fail(df + "/joint", "joint " + std::to_string(dr.joint + 1) + " is mapped twice");
      }
      dr.node_id = static_cast<int>(p.integer(dj, df, "node_id", 1, 127, ""));
      if (!nodes.insert(dr.node_id).second) {
        p.fail(df + "/node_id", "node " + std::to_string(dr.node_id) + " used twice on this bus");
      }
      dr.increments_per_revolution =
          p.integer(dj, df, "increments_per_revolution", 2, 1LL << 30, "");
      dr.zero_offset =
          p.integer(dj, df, "zero_offset", -(1LL << 30), 1LL << 30, " [increments]", true, 0);
      const long long dir = p.integer(dj, df, "direction", -1, 1, "", true, 1);
      if (dir == 0) p.fail(df + "/direction", "expected 1 or -1, got 0");
      dr.direction = static_cast<int>(dir);
      dr.rated_torque = p.positive(dj, df, "rated_torque", "[N·m]");
      bus.drives.push_back(dr);
    }
    for (const auto& pdo_list : {&m.tpdos, &m.rpdos}) {
      for (const PdoSpec& s : *pdo_list) {
        if (!bus.fd() && s.bytes() > 8) {
          p.fail("/pdos", "PDO " + std::to_string(s.number) + " carries " +
                              std::to_string(s.bytes()) +
                              " bytes: expected at most 8 on classic bus " + bf);
        }
      }
    }
    m.buses.push_back(bus);
  }
  for (int j = 0; j < core::kAllJoints; ++j) {
    if (joint_seen[static_cast<std::size_t>(j)] == 0) {
      p.fail("/buses",
             "expected a drive for every joint 1..7, joint " + std::to_string(j + 1) + " has none");
    }
  }
  return m;
}

CanopenMapping canMappingOf(const core::DeviceModel& model) {
  const std::string origin = model.source.empty() ? model.name : model.source;
  if (model.can.json.empty()) {
    throw core::DeviceModelError(origin, "/can",
                                 "expected a CAN mapping (the description has none; see "
                                 "resources/devices/reference-canopen.json)");
  }
  return parseCanMapping(model.can.json, origin);
}

std::string canMappingToJson(const CanopenMapping& m) {
  Json doc;
  doc["load_limit_percent"] = m.load_limit * 100.0;
  doc["heartbeat_producer_ms"] = m.heartbeat_producer_ms;
  doc["heartbeat_timeout_ms"] = m.heartbeat_timeout_ms;
  doc["sdo_timeout_ms"] = m.sdo_timeout_ms;
  auto pdos = [](const std::vector<PdoSpec>& list) {
    Json arr = Json::array();
    for (const auto& s : list) {
      Json objs = Json::array();
      for (PdoObject o : s.objects)
        objs.push_back(toString(o));
      arr.push_back(
          {{"number", s.number}, {"transmission", s.sync ? "sync" : "event"}, {"objects", objs}});
    }
    return arr;
  };
  doc["pdos"] = {{"tpdo", pdos(m.tpdos)}, {"rpdo", pdos(m.rpdos)}};
  Json buses = Json::array();
  for (const auto& b : m.buses) {
    Json drives = Json::array();
    for (const auto& d : b.drives) {
      drives.push_back({{"joint", d.joint + 1},
                        {"node_id", d.node_id},
                        {"increments_per_revolution", d.increments_per_revolution},
                        {"zero_offset", d.zero_offset},
                        {"direction", d.direction},
                        {"rated_torque", d.rated_torque}});
    }
    buses.push_back({{"interface", b.interface_name},
                     {"bitrate", b.bitrate},
                     {"data_bitrate", b.data_bitrate},
                     {"drives", drives}});
  }
  doc["buses"] = buses;
  return doc.dump(2);
}

FrameTime classicFrameTime(int bytes, double bitrate) {
  FrameTime t;
  t.unstuffed_s = (47.0 + 8.0 * bytes) / bitrate;
  t.worst_s = (55.0 + 10.0 * bytes) / bitrate;
  return t;
}

FrameTime fdFrameTime(int bytes, double nominal_bitrate, double data_bitrate) {
  const double crc = bytes <= 16 ? 17.0 : 21.0;
  const double fixed_stuff = bytes <= 16 ? 6.0 : 7.0;
  const double data_bits = 5.0 + 8.0 * bytes + 4.0 + crc;  // ESI + DLC + data + SBC + CRC
  FrameTime t;
  t.unstuffed_s = 30.0 / nominal_bitrate + data_bits / data_bitrate;
  const double dyn_data = std::floor((5.0 + 8.0 * bytes) / 4.0);
  t.worst_s = 34.0 / nominal_bitrate + (data_bits + dyn_data + fixed_stuff) / data_bitrate;
  return t;
}

std::vector<BusLoad> computeBusLoad(const CanopenMapping& m, double rate_hz) {
  std::vector<BusLoad> out;
  for (std::size_t b = 0; b < m.buses.size(); ++b) {
    const BusMapping& bus = m.buses[b];
    BusLoad l;
    l.bus = static_cast<int>(b);
    l.interface_name = bus.interface_name;
    l.drives = static_cast<int>(bus.drives.size());
    l.fd = bus.fd();
    const double br = bus.bitrate;
    auto add = [&](const FrameTime& ft) {
      l.cycle_time_unstuffed_s += ft.unstuffed_s;
      l.cycle_time_worst_s += ft.worst_s;
      ++l.frames_per_cycle;
    };
    add(classicFrameTime(0, br));  // SYNC
    for (const auto* list : {&m.tpdos, &m.rpdos}) {
      for (const PdoSpec& s : *list) {
        if (!s.sync) continue;
        for (std::size_t d = 0; d < bus.drives.size(); ++d) {
          add(bus.fd() ? fdFrameTime(s.bytes(), br, bus.data_bitrate)
                       : classicFrameTime(s.bytes(), br));
        }
      }
    }
    l.load_unstuffed = l.cycle_time_unstuffed_s * rate_hz;
    l.load_worst = l.cycle_time_worst_s * rate_hz;
    l.over_limit = l.load_worst > m.load_limit;
    out.push_back(l);
  }
  return out;
}

std::string checkBusLoad(const CanopenMapping& m, double rate_hz) {
  for (const BusLoad& l : computeBusLoad(m, rate_hz)) {
    if (!l.over_limit) continue;
    char buf[320];
    std::snprintf(buf, sizeof(buf),
                  "bus %d (%s): worst-case load %.1f %% at %g Hz exceeds the limit %g %% "
                  "(unstuffed %.1f %%); split the drives over more buses, use CAN FD or lower "
                  "the rate",
                  l.bus, l.interface_name.c_str(), 100.0 * l.load_worst, rate_hz,
                  100.0 * m.load_limit, 100.0 * l.load_unstuffed);
    return buf;
  }
  return {};
}

}  // namespace hapticon::device
