#pragma once
// Counter-based random numbers: the value drawn for (seed, stream, counter) is a
// pure function of those three integers. Each cell is one stream and the step
// is the counter, so the noise does not depend on thread scheduling, and a
// checkpoint needs to store no generator state (the step number is enough).
#include <cmath>
#include <cstdint>

namespace cellfield::solver {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline std::uint64_t hash3(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  return splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ counter);
}

// Uniform in (0, 1), 53 random bits.
inline double uniform01(std::uint64_t bits) { return (double(bits >> 11) + 0.5) * 0x1.0p-53; }

// A standard normal variate (Box-Muller) for (seed, stream, counter).
inline double normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  const std::uint64_t h = hash3(seed, stream, counter);
  const double u1 = uniform01(h);
  const double u2 = uniform01(splitmix64(h));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace cellfield::solver
