// SPDX-License-Identifier: MIT
#pragma once
// A unit's measured Z-width boundary as data (docs/haptics.md, "Limits and passivity"): for each
// loop rate, velocity source (the rendering's estimator) and hand condition, the largest stable
// wall stiffness K for each virtual damping B, as measured by `hapticon-cli zwidth`, with the
// margin the scene keeps from it. It travels in the device description's `zwidth` section
// (docs/device-description.md); a description without one gets the conservative default below.
//
// allowedStiffness(limit, B): the largest stiffness [N/m] a rendering of damping B [N·s/m] may
// use:
//   - a measured curve, B inside its damping range: margin * K(B), K interpolated linearly in
//     log K against log B between the neighbouring points (linearly in B on a segment that
//     starts at B = 0 or ends at K = 0, where a logarithm does not exist);
//   - a measured curve, B outside its range: the smaller of margin * K at the nearest point and
//     the conservative default (nothing outside what was measured is trusted more than theory);
//   - no measured curve: the conservative default, the sampled wall's passivity condition of
//     Colgate and Schenkel with the delay of Diolaiti et al., counting only the device's own
//     damping b_dev at the handle (the hand released):
//         K <= (b_dev - B) / ((1/2 + delay_cycles) T),   0 when B >= b_dev.
//
// Threads: plain data and pure functions; allowedStiffness is real-time safe, the rest allocates
// (setup only).

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace hapticon::core {

struct ZWidthPoint {
  double damping = 0.0;        // virtual damping B [N·s/m], >= 0
  double max_stiffness = 0.0;  // the largest stable K at that B [N/m], >= 0
};

// One measured boundary.
struct ZWidthCurve {
  double rate_hz = 1000.0;  // the loop rate it was measured at [Hz]
  std::string source;       // the velocity source: an estimator's name ("nmkf", "window", ...)
  std::string hand;         // the hand condition: "released" (no hand) or "grasp"
  std::vector<ZWidthPoint> points;  // strictly increasing damping, at least one
};

inline constexpr std::size_t kMaxZWidthCurves = 128;
inline constexpr std::size_t kMaxZWidthPoints = 128;
inline constexpr double kZWidthMaxStiffness = 1e6;  // [N/m], a bound on what a file may claim
inline constexpr double kZWidthMaxDamping = 1e3;    // [N·s/m]
inline constexpr double kDefaultZWidthMargin = 0.5;
inline constexpr const char* kHandReleased = "released";

// The description's `zwidth` section: every curve measured on this unit, and the margin.
struct ZWidthBoundary {
  double margin = kDefaultZWidthMargin;  // fraction of the measured K a rendering may use, (0, 1]
  std::vector<ZWidthCurve> curves;
  std::string provenance_json;  // the bench's settings and date, as JSON text (empty: none)

  bool empty() const { return curves.empty(); }
  // The curve for (rate, source, hand), rate matched within 0.5 Hz; nullptr when not measured.
  const ZWidthCurve* find(double rate_hz, std::string_view source, std::string_view hand) const;
};

// Why a boundary was refused (a field as a JSON pointer below the section, and the reason).
// Checks the curves' order, ranges and uniqueness; returns an empty string when valid.
std::string validate(const ZWidthBoundary& boundary);

// The boundary on a point's damping from the curve's points alone (inside the range:
// interpolated; outside: the nearest point's stiffness) [N/m].
double boundaryStiffness(const ZWidthCurve& curve, double damping) noexcept;

// The conservative default: (b_dev - B) / ((1/2 + delay_cycles) T), at least 0 [N/m].
double conservativeStiffness(double device_damping, double period, double delay_cycles,
                             double damping) noexcept;

// What a rendering at one rate may use: a measured curve (with the margin) or the default.
struct ZWidthLimit {
  bool measured = false;  // `points` come from a measured curve
  std::vector<ZWidthPoint> points;
  double margin = kDefaultZWidthMargin;
  double period = 1e-3;         // T [s]
  double delay_cycles = 1.0;    // the rendering's delay beyond the hold [cycles]
  double device_damping = 0.0;  // b_dev at the handle [N·s/m], for the default
  std::string
      description;  // one line for reports: "measured: nmkf, 1000 Hz, hand released, margin 0.5"
};

// The largest stiffness [N/m] allowed at damping B [N·s/m] (see the top of this file).
double allowedStiffness(const ZWidthLimit& limit, double damping) noexcept;
// The largest damping [N·s/m] allowed at K = 0 (searched on the curve, or b_dev by default).
double allowedDamping(const ZWidthLimit& limit) noexcept;

// The limit for a rendering at rate_hz with the given velocity source, the hand released: the
// boundary's curve when it has one, else the conservative default with device_damping.
ZWidthLimit zwidthLimit(const ZWidthBoundary& boundary, double rate_hz, std::string_view source,
                        double delay_cycles, double device_damping);

}  // namespace hapticon::core
