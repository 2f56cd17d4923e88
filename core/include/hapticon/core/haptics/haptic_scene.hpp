// SPDX-License-Identifier: MIT
#pragma once
// The haptic test scene (docs/haptics.md): a virtual wall, a solid sphere and a spring the
// operator switches on and tunes to feel a new unit before any robot is connected. The scene is
// rendered through the external wrench command path like any other client (stream/scene_runner.hpp
// computes it from the telemetry and posts it through a CommandArbiter); this file is only the
// physics: plain data, validation and the force law.
//
// Elements, all in the base frame, handle point p [m], its velocity v [m/s]:
//   - wall: a plane through `point` with unit normal n into free space; penetration
//     d = -n·(p - point). For d > 0, f = max(0, k d - b n·v) n (one-sided: it never pulls).
//   - sphere: solid, centre c, radius r; the handle is kept out. u = (p - c)/|p - c|,
//     d = r - |p - c|. For d > 0, f = max(0, k d - b u·v) u (radial, never pulling inwards).
//   - spring: anchor a, rest length 0: f = -k (p - a) - b v, everywhere.
// The total force is clamped to |f| <= max_force (direction kept); the torque is zero.
//
// Limits (sceneLimits): the elements' stiffness and damping share one passivity budget at the
// loop rate, after Colgate & Schenkel (sampled virtual wall with a zero-order hold: passive when
// the physical damping b_h exceeds K T/2 + B) with the scene's one cycle of extra delay
// t_d = T (Diolaiti et al. 2006: K (T/2 + t_d)):
//     sum over enabled elements of  K_i (T/2 + T) + B_i  <=  kHandleDamping.
// kHandleDamping is the damping the scene counts on at the handle (docs/haptics.md gives the
// reasoning): it makes K_max = kHandleDamping / (1.5 T): 6667 N/m at 1 kHz, 26667 N/m at 4 kHz.
//
// Threads: plain data and pure functions; wrench() is real-time safe (no allocation, no
// exception). validate() and parse/serialise allocate (setup only).

#include <array>
#include <stdexcept>
#include <string>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

// The physical damping [N·s/m] the scene's passivity budget counts on at the handle.
inline constexpr double kHandleDamping = 10.0;
inline constexpr double kSceneMaxForce = 10.0;    // upper bound of max_force [N]
inline constexpr double kSceneMaxDistance = 0.5;  // |coordinate| of any point [m]
inline constexpr double kSceneMaxRadius = 0.2;    // [m]
inline constexpr double kSceneDelayCycles = 1.0;  // the runner's delay, in the budget

struct SceneWall {
  bool enabled = false;
  Vec3 point = Vec3::Zero();          // a point on the plane [m]
  Vec3 normal = Vec3(1.0, 0.0, 0.0);  // into free space (normalised by validate/wrench)
  double stiffness = 1500.0;          // [N/m]
  double damping = 3.0;               // [N·s/m]
};

struct SceneSphere {
  bool enabled = false;
  Vec3 centre = Vec3(0.0, 0.0, 0.04);  // [m]
  double radius = 0.03;                // [m]
  double stiffness = 800.0;            // [N/m]
  double damping = 2.0;                // [N·s/m]
};

struct SceneSpring {
  bool enabled = false;
  Vec3 anchor = Vec3::Zero();  // [m]
  double stiffness = 100.0;    // [N/m]
  double damping = 1.0;        // [N·s/m]
};

struct HapticScene {
  SceneWall wall;
  SceneSphere sphere;
  SceneSpring spring;
  double max_force = 8.0;  // clamp of |f| [N], (0, kSceneMaxForce]
  // Positions are relative to the handle's position when the scene starts (the runner adds it
  // at its first valid sample); false: absolute, base frame.
  bool relative = true;

  bool anyEnabled() const { return wall.enabled || sphere.enabled || spring.enabled; }
  // The same scene with every position moved by `by` [m] (relative -> absolute).
  HapticScene shifted(const Vec3& by) const;
};

// The limits at a loop rate [Hz].
struct SceneLimits {
  double rate_hz = 1000.0;
  double period = 1e-3;                 // T [s]
  double budget = kHandleDamping;       // [N·s/m]
  double max_stiffness = 0.0;           // budget / ((0.5 + delay) T) [N/m], one element with B = 0
  double max_damping = kHandleDamping;  // [N·s/m], one element with K = 0
  // What a scene uses of the budget: sum of K (0.5 + delay) T + B over enabled elements.
  double used(const HapticScene& s) const;
};
SceneLimits sceneLimits(double rate_hz);

// A scene refused: what() reads "scene: <element>.<parameter>: expected ..., got ...".
class SceneError : public std::invalid_argument {
 public:
  SceneError(std::string parameter, const std::string& message);
  const std::string& parameter() const { return parameter_; }  // "wall.stiffness", "file", ...
  const std::string& message() const { return message_; }      // the text after the parameter

 private:
  std::string parameter_;
  std::string message_;
};

// Throws SceneError naming the first bad parameter, its value and the expected range.
void validate(const HapticScene& scene, const SceneLimits& limits);

// Per-element state of one evaluation.
struct SceneContact {
  bool wall = false;              // penetrating the wall
  bool sphere = false;            // inside the sphere
  double wall_penetration = 0.0;  // d [m] (0 when outside)
  double sphere_penetration = 0.0;
  double spring_stretch = 0.0;  // |p - a| [m] (0 when the spring is off)
  bool clamped = false;         // |f| was clamped to max_force
};

// The scene's wrench at handle point p [m] with velocity v [m/s] (f [N]; n = 0), base frame.
// Pure, real-time safe. A scene that fails validate() still gives a finite result.
Vec6 wrench(const HapticScene& scene, const Vec3& p, const Vec3& v,
            SceneContact* contact = nullptr);

// The JSON scene file (docs/haptics.md, "Scene file"): parse throws SceneError naming the JSON
// pointer ("/wall/stiffness") for a bad or unknown key; the result is validated against limits.
HapticScene parseHapticScene(const std::string& json_text, const std::string& origin,
                             const SceneLimits& limits);
HapticScene loadHapticScene(const std::string& path, const SceneLimits& limits);
std::string hapticSceneToJson(const HapticScene& scene);
// Sets one parameter by its dotted key ("wall.stiffness", "sphere.centre", "max_force",
// "relative", "wall.enabled") from text ("1500", "0,0,0.04", "true"); SceneError on a bad key or
// value. The scene is not validated (call validate once all are set).
void setSceneParameter(HapticScene& scene, const std::string& key, const std::string& value);

}  // namespace hapticon::core
