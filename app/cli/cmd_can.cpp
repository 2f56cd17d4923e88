// SPDX-License-Identifier: MIT
// hapticon-cli CAN commands:
//   busload [--rate HZ] [--can-mapping FILE] [--limit PERCENT]: the load of the CAN mapping per
//       bus (unstuffed and worst case) at the loop rate, and whether it fits the limit;
//   can-interfaces: the SocketCAN interfaces of this machine (none without kernel CAN).
// The mapping is the description's "can" section (global --device FILE), or --can-mapping FILE
// (a description with a "can" section, or the "can" object alone).
#include <cmath>

#include "cli_app.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {

namespace {

struct BusloadOptions {
  double rate = 1000.0;
  std::string mapping_file;
  double limit_percent = -1.0;
};

device::CanopenMapping loadMapping(CliContext& ctx, const std::string& file) {
  if (!file.empty()) return device::loadCanMappingFile(file);
  return device::canMappingOf(ctx.model());
}

void runBusload(CliContext& ctx, const BusloadOptions& o) {
  if (!(std::isfinite(o.rate) && o.rate >= core::kMinEngineRate &&
        o.rate <= core::kMaxEngineRate)) {
    throw CliError("busload --rate: " + std::to_string(o.rate) + " Hz is out of range (expected " +
                   std::to_string(int(core::kMinEngineRate)) + " to " +
                   std::to_string(int(core::kMaxEngineRate)) + " Hz)");
  }
  device::CanopenMapping m;
  try {
    m = loadMapping(ctx, o.mapping_file);
  } catch (const core::DeviceModelError& e) {
    throw CliError(std::string("busload: ") + e.what());
  }
  if (o.limit_percent > 0.0) {
    if (o.limit_percent > 100.0) {
      throw CliError("busload --limit: expected a percentage in (0, 100], got " +
                     std::to_string(o.limit_percent));
    }
    m.load_limit = o.limit_percent / 100.0;
  }
  nlohmann::json buses = nlohmann::json::array();
  bool fits = true;
  for (const device::BusLoad& l : device::computeBusLoad(m, o.rate)) {
    const device::BusMapping& b = m.buses[static_cast<std::size_t>(l.bus)];
    nlohmann::json nodes = nlohmann::json::array();
    for (const auto& d : b.drives)
      nodes.push_back({{"joint", d.joint + 1}, {"node_id", d.node_id}});
    buses.push_back({{"bus", l.bus},
                     {"interface", l.interface_name},
                     {"bitrate", b.bitrate},
                     {"data_bitrate", b.data_bitrate},
                     {"fd", l.fd},
                     {"drives", nodes},
                     {"frames_per_cycle", l.frames_per_cycle},
                     {"cycle_time_unstuffed_s", l.cycle_time_unstuffed_s},
                     {"cycle_time_worst_s", l.cycle_time_worst_s},
                     {"load_unstuffed_percent", 100.0 * l.load_unstuffed},
                     {"load_worst_percent", 100.0 * l.load_worst},
                     {"fits", !l.over_limit}});
    fits = fits && !l.over_limit;
  }
  nlohmann::json doc;
  doc["rate_hz"] = o.rate;
  doc["limit_worst_percent"] = 100.0 * m.load_limit;
  doc["fits"] = fits;
  const std::string why = device::checkBusLoad(m, o.rate);
  if (!why.empty()) doc["refused"] = why;
  doc["buses"] = buses;
  ctx.print(doc);
}

void runInterfaces(CliContext& ctx) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& i : device::listCanInterfaces()) {
    list.push_back(
        {{"name", i.name}, {"index", i.index}, {"up", i.up}, {"mtu", i.mtu}, {"fd", i.mtu == 72}});
  }
  nlohmann::json doc;
  doc["interfaces"] = list;
  if (list.empty()) {
    doc["note"] =
        "no SocketCAN interface found; without kernel CAN use a unix:PATH endpoint served "
        "by hapticon-devsim --listen unix:PATH";
  }
  ctx.print(doc);
}

}  // namespace

void registerCanCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<BusloadOptions>();
  CLI::App* sub = app.add_subcommand(
      "busload",
      "CAN bus load of the mapping per bus at the loop rate (unstuffed 47+8n bits and worst-case "
      "55+10n bits per classic frame, CAN FD formula on FD buses), as JSON");
  sub->add_option("--rate", o->rate, "Loop (SYNC) rate [Hz]")
      ->capture_default_str()
      ->check(finiteIn(core::kMinEngineRate, core::kMaxEngineRate));
  sub->add_option("--can-mapping", o->mapping_file,
                  "A description with a \"can\" section, or the \"can\" object alone (default: "
                  "the description's own)");
  sub->add_option("--limit", o->limit_percent, "Worst-case load limit [%] (default: the mapping's)")
      ->check(positiveUpTo(100.0));
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { runBusload(ctx, *o); }; });

  CLI::App* ifs =
      app.add_subcommand("can-interfaces", "SocketCAN interfaces of this machine, as JSON");
  ifs->callback([&ctx] { ctx.action = [&ctx] { runInterfaces(ctx); }; });
}

}  // namespace hapticon::cli
