// SPDX-License-Identifier: MIT
#pragma once
// Seed derivation for the simulator's random sources (encoders, scenarios): one user seed feeds
// several independent streams through SplitMix64, so that e.g. the encoder noise does not change
// when a scenario draws one more random phase.

#include <cstdint>

namespace hapticon::core::detail {

// SplitMix64 (Steele, Lea, Flood 2014): a well-mixed 64-bit value of (seed, stream).
constexpr std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Stream numbers, one per random source.
inline constexpr std::uint64_t kStreamEncoderShape = 1;  // accuracy-error harmonics
inline constexpr std::uint64_t kStreamEncoderNoise = 2;  // Gaussian measurement noise
inline constexpr std::uint64_t kStreamScenario = 3;      // scenario's own draws (hand motion)

}  // namespace hapticon::core::detail
