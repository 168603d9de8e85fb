#pragma once
// Simulated RGB-D camera and laser scanners behind core's device interfaces. They
// render the current (committed) scene when a new frame is due by sim time and report
// no_data in between. The sensor pose comes from a callback (the world's kinematics)
// and is kept only as ground truth for scoring and recording, never in the frame.

#include <cstdint>
#include <functional>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {

using TimeSource = std::function<double()>;             // sim time [s]
using PoseSource = std::function<Eigen::Isometry3d()>;  // T_world_sensor at the current sim time

// Decides when a sensor running at rate_hz has a new sample: sample k is due at
// k / rate_hz; counting samples keeps the schedule free of accumulated rounding.
class SampleClock {
 public:
  explicit SampleClock(double rate_hz);  // throws unless rate_hz > 0
  // True (once) when a new sample is due at now_s; sample_index() then names it.
  bool due(double now_s);
  std::uint64_t sample_index() const { return static_cast<std::uint64_t>(last_); }

 private:
  double rate_hz_;
  std::int64_t last_ = -1;
};

class SimRgbdCamera final : public RgbdCamera {
 public:
  SimRgbdCamera(const Scene& scene, const RgbdRendererParams& params, TimeSource now_s,
                PoseSource T_world_camera, double rate_hz = 30.0);
  DeviceStatus read(RgbdFrame& frame) override;

  // A staged fault: while covered (a hand or a cloth over the lens) frames keep coming
  // at the camera's rate, black and without depth, as a Kinect delivers them.
  void set_covered(bool covered) { covered_ = covered; }
  bool covered() const { return covered_; }

  // Ground truth of the last frame returned by read() (sim only).
  const Eigen::Isometry3d& last_T_world_camera() const { return last_T_world_camera_; }
  std::uint64_t frames_rendered() const { return frames_; }
  const RgbdRenderer& renderer() const { return renderer_; }

 private:
  const Scene& scene_;
  RgbdRenderer renderer_;
  TimeSource now_s_;
  PoseSource pose_;
  SampleClock clock_;
  Eigen::Isometry3d last_T_world_camera_ = Eigen::Isometry3d::Identity();
  std::uint64_t frames_ = 0;
  bool covered_ = false;
};

class SimLaserScanner final : public LaserScanner {
 public:
  // Scans at params.scan_rate_hz.
  SimLaserScanner(const Scene& scene, const LaserParams& params, TimeSource now_s, PoseSource T_world_laser);
  DeviceStatus read(LaserScan& scan) override;

  const Eigen::Isometry3d& last_T_world_laser() const { return last_T_world_laser_; }
  std::uint64_t scans_rendered() const { return scans_; }

 private:
  const Scene& scene_;
  LaserRenderer renderer_;
  TimeSource now_s_;
  PoseSource pose_;
  SampleClock clock_;
  Eigen::Isometry3d last_T_world_laser_ = Eigen::Isometry3d::Identity();
  std::uint64_t scans_ = 0;
};

}  // namespace cocarry::sim
