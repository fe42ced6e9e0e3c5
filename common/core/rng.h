// A small, portable, seedable random generator (xoshiro256** seeded by SplitMix64).
#pragma once

#include <cstdint>

namespace skylane {

// Mixes two 64-bit values into one seed; used to derive per-episode streams from (seed, k).
uint64_t MixSeed(uint64_t a, uint64_t b);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0);
  uint64_t Next();
  // Uniform integer in [0, n), n > 0; identical on every platform (no std:: distributions).
  uint64_t Uniform(uint64_t n);
  int UniformInt(int lo, int hi_inclusive);
  double UniformReal();  // [0, 1)
  bool Bernoulli(double p) { return UniformReal() < p; }

 private:
  uint64_t s_[4];
};

}  // namespace skylane
