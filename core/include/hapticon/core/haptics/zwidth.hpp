// SPDX-License-Identifier: MIT
#pragma once
// The Z-width bench (docs/haptics.md, "Z-width"): for each velocity source, rate and hand
// condition it finds the largest wall stiffness K that renders stably at each virtual damping B
// of a log grid, by bisection on automated wall tests, on the simulated plant the sim device
// uses (PlantSimulator with the description's friction, drives and encoders) with the engine's
// own wall (ControlLaw), or on a 1-DoF linear plant checked against zwidth_theory.hpp.
//
// Threads: runZWidth() runs the searches on `threads` worker threads it owns and returns when
// they are done; the result does not depend on the thread count (each search is a pure function
// of the settings and its index). The progress callback is called from the workers, one call at
// a time (under a mutex); `cancel` may be set from any thread. Allocates: offline only. One wall
// test's stepping loop (runWallTest) allocates nothing after its set-up.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hapticon/core/haptics/zwidth_theory.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

enum class ZWidthPlant : std::uint8_t { Device, OneDof };
enum class HandCondition : std::uint8_t { Released, Grasping };
const char* toString(HandCondition h);  // "released", "grasping"

// A velocity source: an estimator by factory name with parameter overrides. Spec strings:
// "window" (window_s = 0.02, the commercial SDK's), "window:W_S", "fd-lpf:CUTOFF_HZ", "levant",
// "ti-kf", "ekf", "nmkf" (self-tuned once on a warm-up run, then fixed: docs/haptics.md), and
// "backward" (the plain backward difference, the 1-DoF theory's). Throws std::invalid_argument
// naming the spec and the known forms.
struct VelocitySource {
  std::string spec;       // as given, e.g. "fd-lpf:100"
  std::string estimator;  // factory name ("" for backward)
  std::vector<std::pair<std::string, double>> parameters;
  bool self_tuned = false;
};
VelocitySource parseVelocitySource(std::string_view spec);

// The grasping hand: a mass moving with the handle, and a spring-damper to the hand's reference,
// which pushes in at push_speed until it holds the handle with hold_force against the wall.
// Defaults and literature ranges: docs/haptics.md, "The hand".
struct HandModel {
  double mass = 0.05;        // [kg] (range 0.003 .. 0.3)
  double stiffness = 300.0;  // [N/m] (100 .. 1000)
  double damping = 3.0;      // [N·s/m] (1 .. 5)
  double push_speed = 0.05;  // [m/s]
  double hold_force = 1.0;   // [N]
  double start_gap = 0.002;  // the handle starts this far outside the wall [m]
};

struct ZWidthSettings {
  ZWidthPlant plant = ZWidthPlant::Device;
  OneDofPlant one_dof;  // --plant 1dof: mass, damping, delay (the period comes from each rate)
  std::vector<std::string> sources{"window", "fd-lpf:100", "levant", "ti-kf", "nmkf", "ekf"};
  std::vector<double> rates_hz{1000.0, 2000.0, 4000.0};
  std::vector<HandCondition> hands{HandCondition::Released, HandCondition::Grasping};
  // The search: K in [k_min, k_max] by `bisection_steps` halvings in log K, at `damping_points`
  // values of B log-spaced over [b_min, b_max].
  double k_min = 50.0, k_max = 100000.0;  // [N/m]
  double b_min = 0.3, b_max = 300.0;      // [N·s/m]
  int damping_points = 7;
  int bisection_steps = 7;
  // Optional second search: the largest stable B at this K (0: off), to b_max, on the same grid
  // then bisected.
  double damping_search_stiffness = 0.0;  // [N/m]
  // One wall test.
  double duration_s = 3.0;        // the last two seconds are judged
  double start_depth = 0.002;     // released: the handle starts this far inside the wall [m]
  double preload_n = 0.5;         // released: the weight left uncompensated, along -normal [N]
  double oscillation_counts = 4;  // the criterion's threshold, in encoder counts at the handle
  // An oscillation shrinking faster than this per second is dying out. 0: automatic, 0.95 on the
  // 7-DoF plant (whose quantised, friction-laden limit cycles wander by a few % from one second
  // to the next) and 0.999 on the 1-DoF linear plant (which can only grow or decay).
  double decay_ratio = 0.0;
  HandModel hand;
  double substep_hz = 4000.0;  // the 7-DoF plant's RK4 sub-step rate (docs/haptics.md)
  std::uint64_t seed = 1;
  int threads = 0;  // 0: std::thread::hardware_concurrency()
};

// nullptr when the settings are usable, else the reason (a string literal).
const char* validate(const ZWidthSettings& s);

// One automated wall test.
struct WallTest {
  bool stable = false;
  bool diverged = false;          // the plant failed, a joint reached its stop, or the handle left
  double p2p_last = 0.0;          // peak-to-peak of the true normal position, last second [m]
  double p2p_previous = 0.0;      // the second before [m]
  double threshold = 0.0;         // oscillation_counts encoder counts at the handle [m]
  double wall_energy_last = 0.0;  // the energy the wall put into the handle, last second [J]
  double mean_depth = 0.0;        // mean penetration over the last second [m]
};

struct WallTestPoint {
  double stiffness = 0.0;  // K [N/m]
  double damping = 0.0;    // B [N·s/m]
};

// Everything a wall test needs that does not change from one (K, B) to the next; built once per
// (source, rate, hand): the self-tuned nmkf's parameters come from its warm-up here.
struct WallTestContext {
  ZWidthPlant plant = ZWidthPlant::Device;
  VelocitySource source;
  double rate_hz = 1000.0;
  HandCondition hand = HandCondition::Released;
  std::vector<std::pair<std::string, double>> tuned;  // applied after source.parameters
};
WallTestContext makeWallTestContext(const DeviceModel& model, const ZWidthSettings& s,
                                    const VelocitySource& source, double rate_hz,
                                    HandCondition hand);
WallTest runWallTest(const DeviceModel& model, const ZWidthSettings& s, const WallTestContext& c,
                     const WallTestPoint& point);

struct ZWidthBoundaryPoint {
  double damping = 0.0;         // B [N·s/m]
  double max_stiffness = 0.0;   // the largest stable K found [N/m]; 0: none stable
  double unstable_above = 0.0;  // the smallest unstable K found [N/m]; 0: k_max was stable
  bool done = false;            // false when cancelled before this search finished
};

struct ZWidthSweepCurve {
  std::string source;
  double rate_hz = 0.0;
  HandCondition hand = HandCondition::Released;
  std::vector<ZWidthBoundaryPoint> boundary;
  // The stable region's area in log10 K x log10 B [decades²] over [b_min, b_max] x [k_min, K]:
  // the trapezoid rule over the grid of log10(max(K, k_min) / k_min).
  double area = 0.0;
  double max_damping = 0.0;  // the second search's result [N·s/m] (0: off or none stable)
  bool max_damping_done = false;
  std::vector<std::pair<std::string, double>> tuned;  // the self-tuned source's parameters
  bool complete = false;
};

struct ZWidthResult {
  std::vector<ZWidthSweepCurve> curves;  // sources x rates x hands, in that nesting order
  std::vector<double> damping_grid;
  bool cancelled = false;
  std::size_t wall_tests = 0;  // run
  double wall_clock_s = 0.0;
  int threads = 1;
};

// progress(done, total) in wall tests.
using ZWidthProgress = std::function<void(std::size_t done, std::size_t total)>;

// Throws std::invalid_argument for invalid settings (validate()) or a bad source spec.
ZWidthResult runZWidth(const DeviceModel& model, const ZWidthSettings& s,
                       const ZWidthProgress& progress = {},
                       const std::atomic<bool>* cancel = nullptr);

// The log grid of B the sweep uses.
std::vector<double> dampingGrid(const ZWidthSettings& s);
// The area of a boundary as runZWidth computes it.
double stableArea(const std::vector<ZWidthBoundaryPoint>& boundary, double k_min);

}  // namespace hapticon::core
