#pragma once
// Ray-cast planar laser scanner: one beam per angle step in the scanner's x-y plane
// (x forward, counter-clockwise), cast as 8-wide coherent packets, with Gaussian range
// noise that is a pure function of (seed, scan_index, beam).

#include <cstdint>
#include <numbers>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {

struct LaserParams {
  double angle_min_rad = -135.0 * std::numbers::pi / 180.0;
  double angle_max_rad = 135.0 * std::numbers::pi / 180.0;
  double angle_increment_rad = 0.5 * std::numbers::pi / 180.0;
  double range_min_m = 0.05;
  double range_max_m = 30.0;
  double range_sigma_m = 0.01;  // 1-sigma range noise
  bool noise = true;
  double scan_rate_hz = 25.0;  // scans per second (the simulated device's rate)
  std::uint64_t seed = 2;
  std::uint32_t ray_mask = kRayMaskBaseLaser;  // bodies this scanner sees
};

// SICK S300 on the base: 270 degrees in 0.5 degree steps, 30 m, 25 scans/s.
inline LaserParams sick_s300_params() { return LaserParams{}; }
// Chest laser (a Hokuyo UTM-30LX class scanner): 270 degrees in 0.25 degree steps,
// 0.1-30 m, 40 scans/s. Its tilt is not simulated: the caller gives the pose.
inline LaserParams chest_laser_params() {
  LaserParams p;
  p.angle_increment_rad = 0.25 * std::numbers::pi / 180.0;
  p.range_min_m = 0.1;
  p.scan_rate_hz = 40.0;
  p.seed = 3;
  p.ray_mask = kRayMaskChestLaser;
  return p;
}

class LaserRenderer {
 public:
  explicit LaserRenderer(const LaserParams& params);  // throws on an empty or inverted fan
  // Beams that hit nothing, or nearer than range_min_m / farther than range_max_m,
  // give +infinity. `out` is resized on first use only.
  void render(const Scene& scene, const Eigen::Isometry3d& T_world_laser, double stamp_s,
              std::uint64_t scan_index, LaserScan& out) const;
  int beam_count() const { return beams_; }
  const LaserParams& params() const { return params_; }

 private:
  LaserParams params_;
  int beams_ = 0;
};

}  // namespace cocarry::sim
