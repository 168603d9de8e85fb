#pragma once
// Counter-based random numbers: every value is a pure function of (seed, frame,
// pixel, stream), so a frame is identical whatever the thread count or the order in
// which tiles are rendered.

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace cocarry::sim {

inline std::uint64_t mix64(std::uint64_t x) {
  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Key of one frame (or scan) of one seeded sensor; hashed once per frame.
inline std::uint64_t frame_key(std::uint64_t seed, std::uint64_t frame) { return mix64(mix64(seed) ^ frame); }

// Key of one random stream (< 256) of one pixel or beam within a frame.
inline std::uint64_t noise_key(std::uint64_t frame_key, std::uint64_t index, std::uint64_t stream) {
  return mix64(frame_key ^ (index << 8 | stream));
}

// Approximately standard normal: Irwin-Hall sum of four 16-bit uniforms, rescaled to
// unit variance. Tails stop at +-3.46 sigma, which a sensor model does not miss, and
// it costs one hash instead of a log, a sqrt and a cosine.
inline float normal_from_key(std::uint64_t key) {
  const float s = static_cast<float>(key & 0xffff) + static_cast<float>((key >> 16) & 0xffff) +
                  static_cast<float>((key >> 32) & 0xffff) + static_cast<float>(key >> 48);
  constexpr float kScale = 1.7320508f / 65536.0f;  // sqrt(12 / 4) per unit of the sum
  return (s - 2.0f * 65535.0f) * kScale;
}

// A Gaussian N(0, sigma) rounded to whole pixels and clipped to [-kMax, kMax], drawn
// from a 16-bit uniform u with integer compares only: offset -kMax + (the number of
// thresholds <= u), threshold i at Phi((i - kMax + 1/2) / sigma). A table per 256-wide
// bucket of u holds that count at the bucket's start and the one threshold inside it.
class RoundedGaussianOffset {
 public:
  static constexpr int kMax = 3;
  explicit RoundedGaussianOffset(double sigma_px = 0.0) {
    for (int i = 0; i < 2 * kMax; ++i) {
      const double edge_px = i - kMax + 0.5;
      const double cdf = sigma_px > 0  ? 0.5 * std::erfc(-edge_px / (sigma_px * std::numbers::sqrt2))
                         : edge_px < 0 ? 0.0
                                       : 1.0;  // sigma 0: always offset 0
      thresholds_[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(std::lround(cdf * 65536.0));
    }
    for (std::uint32_t b = 0; b < 256; ++b) {
      const std::uint32_t lo = b << 8, hi = lo + 255;
      Bucket& e = buckets_[b];
      int inside = 0;
      for (std::uint32_t t : thresholds_) {
        if (t <= lo)
          ++e.offset;
        else if (t <= hi) {
          e.threshold = t;
          ++inside;
        }
      }
      if (inside > 1) e.threshold = Bucket::kCount;
    }
  }
  // u < 2^16.
  int operator()(std::uint32_t u) const {
    const Bucket& e = buckets_[u >> 8];
    return e.threshold != Bucket::kCount ? e.offset + (u >= e.threshold) : by_thresholds(u);
  }
  // The definition: what operator() returns for every u.
  int by_thresholds(std::uint32_t u) const {
    int offset = -kMax;
    for (std::uint32_t t : thresholds_) offset += u >= t;
    return offset;
  }
  // Offset 0, without the table: zero_from() <= u < zero_from() + zero_width().
  std::uint32_t zero_from() const { return thresholds_[kMax - 1]; }
  std::uint32_t zero_width() const { return thresholds_[kMax] - thresholds_[kMax - 1]; }

 private:
  struct Bucket {
    static constexpr std::uint32_t kCount = 0xffffffffu;  // two thresholds or more inside: count them
    int offset = -kMax;                                   // at the bucket's first u
    std::uint32_t threshold = 1u << 16;                   // the one inside (none: above every u)
  };
  std::array<std::uint32_t, 2 * kMax> thresholds_{};
  std::array<Bucket, 256> buckets_{};
};

}  // namespace cocarry::sim
