#pragma once
/// Deterministic random numbers whose whole state is four integers.
///
/// Written here rather than taken from <random> or GSL because the state must go into world files and
/// checkpoints as plain JSON integers, and the bit stream (including the conversion to doubles) must be the same
/// with every compiler and standard library: std::uniform_real_distribution and std::normal_distribution are not
/// specified bit-for-bit. The generator is xoshiro256** (Blackman and Vigna), seeded through splitmix64.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace modloco {

/// splitmix64 step: a good 64-bit mixer, also used to derive seeds
inline std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// FNV-1a 64-bit hash of bytes (config hashes, purpose tags)
inline std::uint64_t fnv1a(std::string_view s, std::uint64_t h = 0xcbf29ce484222325ULL) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// seed of a random stream named by (experiment seed, run index, purpose): independent of who runs it or when
inline std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index, std::string_view purpose) {
  std::uint64_t x = seed ^ (fnv1a(purpose) * 0x9e3779b97f4a7c15ULL);
  std::uint64_t a = splitmix64(x);
  x = a ^ (index + 0x632be59bd9b4e019ULL);
  return splitmix64(x);
}

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : s_) w = splitmix64(x);
  }

  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }

  /// uniform in [0, 1) with 53 random bits
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// uniform in [lo, hi)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// true with probability p
  bool bernoulli(double p) { return uniform() < p; }
  /// uniform integer in [0, n), n > 0, unbiased (rejects the top partial block)
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = (0 - n) % n;
    for (;;) {
      const std::uint64_t r = next();
      if (r >= limit) return r % n;
    }
  }
  /// standard normal by the polar Box-Muller method; the second deviate is dropped so that the four words
  /// of state() are the whole state
  double normal() {
    double u, v, s;
    do {
      u = uniform(-1.0, 1.0);
      v = uniform(-1.0, 1.0);
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    return u * std::sqrt(-2.0 * std::log(s) / s);
  }

  State state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  State s_{};
};

}  // namespace modloco
