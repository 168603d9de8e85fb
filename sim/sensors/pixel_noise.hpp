#pragma once
// Counter-based random numbers: every value is a pure function of (seed, frame,
// pixel, stream), so a frame is identical whatever the thread count or the order in
// which tiles are rendered.

#include <cstdint>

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

}  // namespace cocarry::sim
