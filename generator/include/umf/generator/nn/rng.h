// A small, fast, fully specified random number generator (xoshiro256**, seeded by splitmix64).
//
// The standard library's distributions are implementation-defined, so weights, dropout masks and
// noise would differ between standard libraries; this one gives the same stream everywhere for
// the same seed. Not thread-safe: one Rng per thread or per purpose (fork() derives streams).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace umf::nn {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { reseed(seed); }

  void reseed(uint64_t seed) {
    for (uint64_t& word : state_) word = splitmix64(seed);
    has_spare_normal_ = false;
  }

  // Uniform 64-bit integer.
  uint64_t next_u64() {
    const uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 24 random bits (exactly representable as float).
  float uniform() { return static_cast<float>(next_u64() >> 40) * 0x1.0p-24f; }

  // Uniform in [lo, hi).
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }

  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias below 2^-32 for n < 2^32).
  uint64_t below(uint64_t n) {
    return static_cast<uint64_t>((static_cast<unsigned __int128>(next_u64()) * n) >> 64);
  }

  // Standard normal (Box-Muller in double, pairs cached).
  float normal() {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    double u1 = 0.0;
    while (u1 <= 0.0) u1 = static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
    const double u2 = static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 6.283185307179586476925 * u2;
    spare_normal_ = static_cast<float>(radius * std::sin(angle));
    has_spare_normal_ = true;
    return static_cast<float>(radius * std::cos(angle));
  }

  // An independent stream derived from this one (for per-layer or per-thread generators).
  Rng fork() { return Rng(next_u64() ^ 0x9E3779B97F4A7C15ull); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t splitmix64(uint64_t& x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  uint64_t state_[4];
  bool has_spare_normal_ = false;
  float spare_normal_ = 0.f;
};

// n standard normals drawn from rng (noise buffers of the flows and their tests).
inline std::vector<float> normals(size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (float& x : v) x = rng.normal();
  return v;
}

// An independent, reproducible stream per (seed, purpose, index): a training run's epoch
// shuffles, step noise and the like, so that a resumed run draws what an uninterrupted one would.
inline Rng stream(uint64_t seed, uint64_t purpose, uint64_t index) {
  return Rng(seed ^ (purpose * 0x9E3779B97F4A7C15ull) ^ (index * 0xD1B54A32D192ED03ull));
}

}  // namespace umf::nn
