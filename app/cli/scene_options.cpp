// SPDX-License-Identifier: MIT
#include "scene_options.hpp"

#include <filesystem>
#include <sstream>

#include "cli_app.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {

void addSceneOptions(CLI::App* sub, SceneOptions& o) {
  sub->add_option("--scene", o.spec,
                  "Render the haptic test scene through the command path (docs/haptics.md): a "
                  "scene file (FILE.json), or elements with their defaults, comma-separated: "
                  "wall, sphere, spring (placed at the handle's first position). Felt only with "
                  "--enable-force")
      ->type_name("FILE|ELEMENTS")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return text.empty() ? "expected a scene file or elements (wall, sphere, spring), got "
                                  "an empty value"
                                : std::string();
          },
          ""));
  sub->add_option("--scene-param", o.params,
                  "Set one scene parameter, KEY=VALUE (repeatable): wall.stiffness=1500, "
                  "wall.point=0,0,0.002, sphere.radius=0.03, spring.damping=1, max_force=5, "
                  "relative=false, ... [SI units]")
      ->type_name("KEY=VALUE");
  sub->add_option("--scene-priority", o.priority,
                  "Run the scene's thread at SCHED_FIFO priority N, 1 to 79: below the engine's "
                  "80 (0, the default: normal scheduling)")
      ->check(helperPriority());
}

std::optional<core::HapticScene> parseSceneOptions(const SceneOptions& o, double rate_hz) {
  if (o.spec.empty()) {
    if (!o.params.empty()) throw CliError("--scene-param: needs --scene");
    return std::nullopt;
  }
  const core::SceneLimits limits = core::sceneLimits(rate_hz);
  core::HapticScene scene;
  std::error_code ec;
  const bool is_file = o.spec.size() > 5 && o.spec.substr(o.spec.size() - 5) == ".json";
  // Anything by that name is read as a file, so a directory or a pipe is refused as such.
  if (is_file || std::filesystem::exists(std::filesystem::symlink_status(o.spec, ec))) {
    try {
      scene = core::loadHapticScene(o.spec, limits);
    } catch (const core::SceneError& e) {
      throw CliError(std::string("--scene: ") + e.what());
    }
  } else {
    std::stringstream ss(o.spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (item == "wall") {
        scene.wall.enabled = true;
      } else if (item == "sphere") {
        scene.sphere.enabled = true;
      } else if (item == "spring") {
        scene.spring.enabled = true;
      } else {
        throw CliError("--scene: '" + item +
                       "' is neither a scene file (FILE.json) nor an element (expected wall, "
                       "sphere, spring, comma-separated)");
      }
    }
  }
  for (const std::string& p : o.params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw CliError("--scene-param: expected KEY=VALUE, got '" + p + "'");
    }
    try {
      core::setSceneParameter(scene, p.substr(0, eq), p.substr(eq + 1));
    } catch (const core::SceneError& e) {
      throw CliError(std::string("--scene-param: ") + e.what());
    }
  }
  try {
    core::validate(scene, limits);
  } catch (const core::SceneError& e) {
    throw CliError(std::string("--scene: ") + e.what());
  }
  return scene;
}

ScenePort::ScenePort(core::Engine& engine, const core::HapticScene& scene, const SceneOptions& o,
                     stream::CommandArbiter* arbiter)
    : spec_(o.spec), arbiter_(arbiter) {
  if (arbiter_ == nullptr) {
    own_arbiter_ = std::make_unique<stream::CommandArbiter>(
        [&engine](const core::ExternalWrenchCommand& c) { engine.postExternalWrench(c); });
    arbiter_ = own_arbiter_.get();
  }
  source_ = arbiter_->addSource("scene");
  auto sub = engine.subscribe();
  if (!sub) throw std::runtime_error("--scene: no telemetry subscription left for the scene");
  stream::SceneRunnerOptions ro;
  ro.rt_priority = o.priority;
  stream::CommandArbiter* target = arbiter_;
  const int source = source_;
  runner_ = std::make_unique<stream::SceneRunner>(
      std::move(sub), engine.options().rate_hz, target->sinkFor(source),
      [target, source] { target->release(source); }, ro);
  runner_->setScene(scene);
}

void ScenePort::stop() {
  runner_->stop();
}

nlohmann::json ScenePort::report() {
  const stream::SceneRunnerStatus st = runner_->status();
  const auto vec = [](const core::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json doc;
  doc["spec"] = spec_;
  doc["scene"] = nlohmann::json::parse(core::hapticSceneToJson(st.scene));
  doc["placed"] = st.placed;
  doc["origin"] = vec(st.origin);
  doc["limits"] = {{"budget_ns_per_m", runner_->limits().budget},
                   {"used_ns_per_m", runner_->limits().used(st.scene)},
                   {"max_stiffness_n_per_m", runner_->limits().max_stiffness}};
  doc["samples"] = st.samples;
  doc["evaluated"] = st.evaluated;
  doc["posted"] = st.posted;
  doc["skipped"] = {{"invalid", st.skipped_invalid}, {"force_off", st.skipped_force_off}};
  doc["releases"] = st.releases;
  doc["dropped"] = st.dropped;
  doc["contact_cycles"] = {{"wall", st.wall_contact_cycles},
                           {"sphere", st.sphere_contact_cycles},
                           {"clamped", st.clamped_cycles}};
  doc["peak_force_n"] = st.peak_force;
  doc["peak_penetration_m"] = {{"wall", st.peak_wall_penetration},
                               {"sphere", st.peak_sphere_penetration}};
  doc["last"] = {{"handle_position", vec(st.handle_position)},
                 {"force", vec(st.force)},
                 {"wall_penetration", st.contact.wall_penetration},
                 {"sphere_penetration", st.contact.sphere_penetration}};
  if (st.latency_count == 0) {
    doc["latency_us"] = {{"count", 0}, {"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  } else {
    doc["latency_us"] = {{"count", st.latency_count},
                         {"p50", st.latency_us.p50},
                         {"p99", st.latency_us.p99},
                         {"max", st.latency_us.max}};
  }
  doc["delay_cycles"] = {{"0", st.delay_cycles[0]},
                         {"1", st.delay_cycles[1]},
                         {"2", st.delay_cycles[2]},
                         {"3", st.delay_cycles[3]},
                         {"4+", st.delay_cycles[4]}};
  // Every source of the arbiter (the scene, and the command port when the run has one).
  std::uint64_t refused = 0;
  nlohmann::json sources = nlohmann::json::array();
  for (const stream::CommandSourceStatus& src : arbiter_->sources(stream::monotonicSeconds())) {
    if (src.id == source_) refused = src.refused;
    sources.push_back({{"name", src.name},
                       {"posted", src.posted},
                       {"refused", src.refused},
                       {"owner", src.owner}});
  }
  doc["refused"] = refused;
  doc["sources"] = sources;
  doc["scheduler"] = runner_->scheduler();
  return doc;
}

}  // namespace hapticon::cli
