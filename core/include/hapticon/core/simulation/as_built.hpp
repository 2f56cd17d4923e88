// SPDX-License-Identifier: MIT
#pragma once
// As-built units: a description perturbed the way a real unit differs from its drawing, for the
// calibration's tests and figures (docs/calibration.md, "As-built units"). From a seed: encoder
// zero offsets up to ±offset_deg, every mass scaled by a factor in [1 − mass, 1 + mass], the wrist
// bodies' centres of mass moved by up to ±com_mm per axis, the gravity vector tilted by up to
// tilt_deg in a random direction, viscous and Coulomb friction on every joint. Deterministic.

#include <cstdint>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

struct AsBuiltSpread {
  double offset_deg = 3.0;
  double mass = 0.3;
  double com_mm = 5.0;
  double tilt_deg = 5.0;
  bool friction = true;
};

DeviceModel makeAsBuiltUnit(const DeviceModel& nominal, std::uint64_t seed,
                            const AsBuiltSpread& spread = {});

}  // namespace hapticon::core
