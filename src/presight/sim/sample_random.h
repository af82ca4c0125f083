// Counter-based random numbers for the renderer: every pixel, texel and sample draws from a stream
// determined only by (seed, what, index), never by thread order, so renders are identical for a given
// seed whatever the number of threads.
//
// A stream hashes its key with the SplitMix64 finalizer and then steps a SplitMix64 sequence; the
// numbers are not cryptographic, only well mixed and reproducible on every machine.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace presight::sim {

// The SplitMix64 finalizer: a bijective 64-bit mix.
inline uint64_t MixBits(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

class SampleStream {
 public:
  // The stream of (seed, domain, a, b): `domain` names the use (pixel jitter, noise, texel paths), a and
  // b the element (pixel index and sample, texel index).
  SampleStream(uint64_t seed, uint64_t domain, uint64_t a, uint64_t b = 0)
      : state_(MixBits(MixBits(MixBits(seed ^ 0x9e3779b97f4a7c15ULL) ^ domain) + a * 0x9e3779b97f4a7c15ULL) ^
               (b * 0xd1b54a32d192ed03ULL)) {}

  uint64_t NextBits() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return MixBits(state_);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(NextBits() >> 11) * 0x1.0p-53; }
  // Standard normal (Box-Muller on two uniforms).
  double Gaussian() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  // Gaussian() evaluated in single precision from the same two uniforms (so the same draw to within
  // float rounding, about 1e-6), several times cheaper: for camera noise, which is rounded to 8 bits.
  float GaussianFloat() {
    const float u1 = static_cast<float>(1.0 - Uniform());  // (0, 1]
    const float u2 = static_cast<float>(Uniform());
    return std::sqrt(-2.0f * std::log(u1)) * std::cos(2.0f * std::numbers::pi_v<float> * u2);
  }

 private:
  uint64_t state_;
};

// Domains of the streams used in sim (distinct constants keep the streams independent).
inline constexpr uint64_t kDomainPixelJitter = 1;
inline constexpr uint64_t kDomainNoise = 2;
inline constexpr uint64_t kDomainTexel = 3;

}  // namespace presight::sim
