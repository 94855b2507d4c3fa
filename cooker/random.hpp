#pragma once
// The cooker's one random source: xoshiro256** seeded through SplitMix64
// (Blackman & Vigna 2018). Hand-rolled instead of <random> because the standard
// distributions are implementation-defined: the same seed must give the same
// packing with any standard library, compiler or thread count.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace fdem::cooker {

inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Stream tags: the phase in the top byte, an index (cell, sphere, chunk) below,
// so no two draws of one run ever share a stream.
enum class Stream : std::uint64_t { cell_volume = 1, seeding = 2, quality = 3, inside_rays = 4 };
inline std::uint64_t stream(Stream phase, std::uint64_t index) {
  return (static_cast<std::uint64_t>(phase) << 56) | (index & ((1ULL << 56) - 1));
}

class Rng {
public:
  // `stream` separates independent sequences drawn from one user seed (radii,
  // positions, quality sampling), so adding draws to one phase never shifts
  // another phase's numbers.
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) {
    std::uint64_t sm = seed ^ (0xd1b54a32d192ed03ULL * (stream + 1));
    for (auto& w : s_) w = splitmix64(sm);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Uniform integer in [0, n), n > 0 (bias below n · 2^-53, irrelevant here).
  std::uint64_t below(std::uint64_t n) {
    const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1;
  }

  // Standard normal by Box-Muller (both values used, one cached).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0.0;
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double rho = std::sqrt(-2.0 * std::log(u1));
    spare_ = rho * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return rho * std::cos(2.0 * std::numbers::pi * u2);
  }

private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

} // namespace fdem::cooker
