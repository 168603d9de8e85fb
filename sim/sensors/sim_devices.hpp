#pragma once
// Simulated RGB-D camera and laser scanners behind core's device interfaces. They
// capture the current (committed) scene when a new sample is due by sim time and report
// no_data in between. The sensor pose comes from a callback (the world's kinematics)
// and is kept only as ground truth for scoring and recording, never in the frame.
//
// The camera may deliver with a latency, as a Kinect does: a frame exposed at t reaches
// read() at the first call at or after t + latency, stamped t. The latency is what
// lets the frame render on a thread of its own while the world simulates on: the render
// only reads the scene as it was committed at exposure, so the scene must stay
// untouched until the frame is delivered (give the camera a scene of its own), and the
// result is the same however fast the render thread runs.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {

using TimeSource = std::function<double()>;             // sim time [s]
using PoseSource = std::function<Eigen::Isometry3d()>;  // T_world_sensor at the current sim time
// Called on the reading thread when a sample is captured, before the pose source: brings
// the sensor's scene to the current sim time (and commits it). Empty: the scene is kept
// current by its owner.
using CaptureHook = std::function<void()>;

// Decides when a sensor running at rate_hz has a new sample: sample k is due at
// k / rate_hz; counting samples keeps the schedule free of accumulated rounding.
class SampleClock {
 public:
  explicit SampleClock(double rate_hz);  // throws unless rate_hz > 0
  // True (once) when a new sample is due at now_s; sample_index() then names it.
  bool due(double now_s);
  // Whether due(now_s) would be true, without taking the sample.
  bool would_be_due(double now_s) const;
  std::uint64_t sample_index() const { return static_cast<std::uint64_t>(last_); }

 private:
  std::int64_t index_at(double now_s) const;

  double rate_hz_;
  std::int64_t last_ = -1;
};

class SimRgbdCamera final : public RgbdCamera {
 public:
  // latency_s in [0, 1 / rate_hz]: 0 renders inside read(); more renders on a thread of
  // the camera's own between exposure and delivery. Throws std::invalid_argument for a
  // latency outside that range or missing sources.
  // before_render runs where the frame renders (the render thread when latency_s > 0),
  // after before_capture: e.g. the scene's commit, off the caller's thread.
  SimRgbdCamera(const Scene& scene, const RgbdRendererParams& params, TimeSource now_s,
                PoseSource T_world_camera, double rate_hz = 30.0, double latency_s = 0.0,
                CaptureHook before_capture = {}, CaptureHook before_render = {});
  ~SimRgbdCamera() override;
  SimRgbdCamera(const SimRgbdCamera&) = delete;
  SimRgbdCamera& operator=(const SimRgbdCamera&) = delete;
  DeviceStatus read(RgbdFrame& frame) override;

  // A staged fault: while covered (a hand or a cloth over the lens) frames keep coming
  // at the camera's rate, black and without depth, as a Kinect delivers them.
  void set_covered(bool covered) { covered_ = covered; }
  bool covered() const { return covered_; }

  // Ground truth of the last frame returned by read() (sim only).
  const Eigen::Isometry3d& last_T_world_camera() const { return last_T_world_camera_; }
  std::uint64_t frames_rendered() const { return frames_; }  // frames delivered by read()
  // Blocks until a frame that read() at now_s would deliver has rendered, so that a
  // caller timing its cycle (the tracker's cost) does not time the render it waited for.
  void wait_for_due_frame(double now_s);
  double latency_s() const { return latency_s_; }

 private:
  // The frame being exposed or rendered, and what it was exposed with.
  struct Capture {
    RgbdFrame frame;
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    double stamp_s = 0;
    std::uint64_t index = 0;
    bool covered = false;
  };
  void capture(double now_s);
  void render(Capture& c);
  void render_loop();
  void wait_rendered();
  bool delivery_due(double now_s) const;

  const Scene& scene_;
  RgbdRenderer renderer_;
  TimeSource now_s_;
  PoseSource pose_;
  SampleClock clock_;
  double latency_s_;
  CaptureHook before_capture_, before_render_;
  Capture pending_;
  bool in_flight_ = false;  // pending_ was captured and is not delivered yet
  Eigen::Isometry3d last_T_world_camera_ = Eigen::Isometry3d::Identity();
  std::uint64_t frames_ = 0;
  bool covered_ = false;

  // Render thread (latency > 0 only): renders pending_ when render_requested_.
  std::mutex mutex_;
  std::condition_variable wake_;
  bool render_requested_ = false, stop_ = false;
  std::thread thread_;
};

class SimLaserScanner final : public LaserScanner {
 public:
  // Scans at params.scan_rate_hz.
  SimLaserScanner(const Scene& scene, const LaserParams& params, TimeSource now_s, PoseSource T_world_laser,
                  CaptureHook before_capture = {});
  DeviceStatus read(LaserScan& scan) override;

  const Eigen::Isometry3d& last_T_world_laser() const { return last_T_world_laser_; }
  std::uint64_t scans_rendered() const { return scans_; }

 private:
  const Scene& scene_;
  LaserRenderer renderer_;
  TimeSource now_s_;
  PoseSource pose_;
  SampleClock clock_;
  CaptureHook before_capture_;
  Eigen::Isometry3d last_T_world_laser_ = Eigen::Isometry3d::Identity();
  std::uint64_t scans_ = 0;
};

}  // namespace cocarry::sim
