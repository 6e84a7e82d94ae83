#pragma once
// Deterministic random streams. Every draw in wts comes from a stream keyed by (seed, purpose, indices...),
// so results never depend on thread count or on how work is split (docs/architecture.md).
// The generator and the distributions are written here, not taken from <random>, whose distributions are
// implementation-defined: the same seed must give the same scene with any standard library.
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace wts {

// SplitMix64 finaliser: a strong 64-bit mix, used for hashing keys and per-pixel counters.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Hash of a key tuple, e.g. StreamKey(seed, kPurposeScene, env).
inline uint64_t StreamKey(std::initializer_list<uint64_t> parts) {
  uint64_t h = 0x243F6A8885A308D3ull;
  for (uint64_t p : parts) h = Mix64(h ^ Mix64(p));
  return h;
}

// Uniform double in [0, 1) from a 64-bit value (53 high bits).
constexpr double ToUnit(uint64_t x) {
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

// xoshiro256** seeded through SplitMix64. Small value type: copy it to fork a stream.
class Rng {
 public:
  explicit Rng(uint64_t key = 0) {
    uint64_t x = key;
    for (auto& si : s_) {
      x += 0x9E3779B97F4A7C15ull;
      si = Mix64(x);
    }
  }
  Rng(std::initializer_list<uint64_t> key) : Rng(StreamKey(key)) {}

  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  double Uniform() { return ToUnit(Next()); }  // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int UniformInt(int lo, int hi) {  // [lo, hi] inclusive
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(Next() % span);
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  double Normal() {  // Box-Muller, one value per call (no cached state: forks stay independent)
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // A new independent stream derived from this one's key space (does not advance this stream).
  Rng Fork(uint64_t tag) const { return Rng(StreamKey({s_[0], s_[1], s_[2], s_[3], tag})); }

 private:
  static constexpr uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Counter-based normal deviate for (key, index): the same value whatever thread computes it.
inline double HashNormal(uint64_t key, uint64_t index) {
  const uint64_t a = Mix64(key ^ Mix64(2 * index));
  const uint64_t b = Mix64(key ^ Mix64(2 * index + 1));
  const double u1 = 1.0 - ToUnit(a);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * ToUnit(b));
}
inline double HashUniform(uint64_t key, uint64_t index) {
  return ToUnit(Mix64(key ^ Mix64(index)));
}

}  // namespace wts
