// SPDX-License-Identifier: MIT
#pragma once
// LatestValue lives in core/util (the engine uses it too); this name stays for the CANopen code.

#include "hapticon/core/util/latest_value.hpp"

namespace hapticon::device {

using core::LatestValue;

}  // namespace hapticon::device
