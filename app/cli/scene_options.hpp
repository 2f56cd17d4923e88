// SPDX-License-Identifier: MIT
#pragma once
// The haptic scene options of run (docs/haptics.md): --scene SPEC (a scene file, or the elements
// wall, sphere, spring, comma-separated, with their defaults, placed at the handle's first
// position) and --scene-param KEY=VALUE (repeatable: "wall.stiffness=1500"), and ScenePort, which
// owns the SceneRunner posting through a CommandArbiter into the engine (the run's, shared with
// --command, or one of its own).
//
// Threads: ScenePort is built, started, stopped and reported on the command's thread; the runner
// has a thread of its own.

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/scene_runner.hpp"

namespace hapticon::cli {

struct SceneOptions {
  std::string spec;                 // --scene
  std::vector<std::string> params;  // --scene-param
  int priority = 0;                 // --scene-priority
};

void addSceneOptions(CLI::App* sub, SceneOptions& o);

// The scene of --scene and --scene-param at the loop rate (nullopt when --scene is not given);
// CliError ("--scene: ...", "--scene-param: ...") on bad input.
std::optional<core::HapticScene> parseSceneOptions(const SceneOptions& o, double rate_hz);

class ScenePort {
 public:
  // Subscribes the runner and gives it the scene; std::runtime_error when no subscription is left.
  // arbiter: the run's, shared with the command port (--command); null: one of its own.
  ScenePort(core::Engine& engine, const core::HapticScene& scene, const SceneOptions& o,
            stream::CommandArbiter* arbiter = nullptr);
  void stop();  // after the engine has stopped
  // {"spec", "scene": the scene file in force, "origin", "samples", "evaluated", "posted",
  //  "skipped": {...}, "contact_cycles": {...}, "peak_force_n", "peak_penetration_m": {...},
  //  "latency_us": {...}, "delay_cycles": {...}, "scheduler"}.
  nlohmann::json report();

 private:
  std::string spec_;
  std::unique_ptr<stream::CommandArbiter> own_arbiter_;
  stream::CommandArbiter* arbiter_ = nullptr;
  int source_ = 0;
  std::unique_ptr<stream::SceneRunner> runner_;
};

}  // namespace hapticon::cli
