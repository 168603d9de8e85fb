#include "sim/sensors/sim_devices.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry::sim {

SampleClock::SampleClock(double rate_hz) : rate_hz_(rate_hz) {
  if (!(rate_hz > 0))
    throw std::invalid_argument("SampleClock: rate_hz must be > 0, got " + std::to_string(rate_hz));
}

bool SampleClock::due(double now_s) {
  // The epsilon absorbs now_s = steps * step_s landing a hair below k / rate.
  const auto k = static_cast<std::int64_t>(std::floor(now_s * rate_hz_ + 1e-6));
  if (k <= last_) return false;
  last_ = k;
  return true;
}

SimRgbdCamera::SimRgbdCamera(const Scene& scene, const RgbdRendererParams& params, TimeSource now_s,
                             PoseSource T_world_camera, double rate_hz)
    : scene_(scene),
      renderer_(params),
      now_s_(std::move(now_s)),
      pose_(std::move(T_world_camera)),
      clock_(rate_hz) {
  if (!now_s_ || !pose_) throw std::invalid_argument("SimRgbdCamera: time and pose sources must be set");
}

DeviceStatus SimRgbdCamera::read(RgbdFrame& frame) {
  const double now = now_s_();
  if (!clock_.due(now)) return DeviceStatus::no_data;
  last_T_world_camera_ = pose_();
  renderer_.render(scene_, last_T_world_camera_, now, clock_.sample_index(), frame);
  if (covered_) {
    std::fill(frame.rgb.begin(), frame.rgb.end(), std::uint8_t{0});
    std::fill(frame.depth_m.begin(), frame.depth_m.end(), 0.0f);
  }
  ++frames_;
  return DeviceStatus::ok;
}

SimLaserScanner::SimLaserScanner(const Scene& scene, const LaserParams& params, TimeSource now_s,
                                 PoseSource T_world_laser)
    : scene_(scene),
      renderer_(params),
      now_s_(std::move(now_s)),
      pose_(std::move(T_world_laser)),
      clock_(params.scan_rate_hz) {
  if (!now_s_ || !pose_) throw std::invalid_argument("SimLaserScanner: time and pose sources must be set");
}

DeviceStatus SimLaserScanner::read(LaserScan& scan) {
  const double now = now_s_();
  if (!clock_.due(now)) return DeviceStatus::no_data;
  last_T_world_laser_ = pose_();
  renderer_.render(scene_, last_T_world_laser_, now, clock_.sample_index(), scan);
  ++scans_;
  return DeviceStatus::ok;
}

}  // namespace cocarry::sim
