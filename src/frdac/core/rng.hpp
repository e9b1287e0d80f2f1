#pragma once
/// @file rng.hpp
/// Deterministic random numbers. Every stochastic component takes a seed; streams are derived with
/// `derive_seed` so that adding a consumer does not change the others' numbers.

#include <cstdint>
#include <random>

namespace frdac {

using Rng = std::mt19937_64;

/// SplitMix64 mix of a base seed and a stream id: independent, reproducible sub-seeds.
[[nodiscard]] constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace frdac
