// Seeded random draws for the simulator that give the same numbers with every standard library
// (std::uniform_real_distribution / normal_distribution are implementation-defined).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace geoflow {

// SplitMix64 finaliser: a well-mixed 64-bit value from (seed, index), for independent sub-seeds.
inline uint64_t derive_seed(uint64_t seed, uint64_t index) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Uniform in [0, 1) with 53 random bits.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}

// Integer uniform in [0, n) (n > 0); the modulo bias is negligible for the sizes used here.
inline uint64_t uniform_index(std::mt19937_64& rng, uint64_t n) { return rng() % n; }

// Standard normal by Box-Muller (one value per call; simple and reproducible).
inline double gaussian(std::mt19937_64& rng) {
  double u1 = uniform01(rng);
  while (u1 <= 0.0) u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace geoflow
