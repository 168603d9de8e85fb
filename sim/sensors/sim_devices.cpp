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

std::int64_t SampleClock::index_at(double now_s) const {
  // The epsilon absorbs now_s = steps * step_s landing a hair below k / rate.
  return static_cast<std::int64_t>(std::floor(now_s * rate_hz_ + 1e-6));
}

bool SampleClock::due(double now_s) {
  const std::int64_t k = index_at(now_s);
  if (k <= last_) return false;
  last_ = k;
  return true;
}

bool SampleClock::would_be_due(double now_s) const { return index_at(now_s) > last_; }

SimRgbdCamera::SimRgbdCamera(const Scene& scene, const RgbdRendererParams& params, TimeSource now_s,
                             PoseSource T_world_camera, double rate_hz, double latency_s,
                             CaptureHook before_capture, CaptureHook before_render)
    : scene_(scene),
      renderer_(params),
      now_s_(std::move(now_s)),
      pose_(std::move(T_world_camera)),
      clock_(rate_hz),
      latency_s_(latency_s),
      before_capture_(std::move(before_capture)),
      before_render_(std::move(before_render)) {
  if (!now_s_ || !pose_) throw std::invalid_argument("SimRgbdCamera: time and pose sources must be set");
  // One frame in flight at most: a longer latency would need a scene per frame.
  if (!(latency_s >= 0 && latency_s <= 1.0 / rate_hz + 1e-12))
    throw std::invalid_argument("SimRgbdCamera: latency_s must be in [0, 1 / rate_hz], got " +
                                std::to_string(latency_s));
  if (latency_s_ > 0) thread_ = std::thread([this] { render_loop(); });
}

SimRgbdCamera::~SimRgbdCamera() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SimRgbdCamera::render(Capture& c) {
  if (before_render_) before_render_();
  renderer_.render(scene_, c.T_world_camera, c.stamp_s, c.index, c.frame);
  if (c.covered) {
    std::fill(c.frame.rgb.begin(), c.frame.rgb.end(), std::uint8_t{0});
    std::fill(c.frame.depth_m.begin(), c.frame.depth_m.end(), 0.0f);
  }
}

void SimRgbdCamera::render_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return render_requested_ || stop_; });
    if (stop_) return;
    lock.unlock();
    render(pending_);
    lock.lock();
    render_requested_ = false;
    wake_.notify_all();
  }
}

void SimRgbdCamera::wait_rendered() {
  std::unique_lock lock(mutex_);
  wake_.wait(lock, [this] { return !render_requested_; });
}

void SimRgbdCamera::capture(double now_s) {
  if (before_capture_) before_capture_();
  pending_.T_world_camera = pose_();
  pending_.stamp_s = now_s;
  pending_.index = clock_.sample_index();
  pending_.covered = covered_;
  in_flight_ = true;
  if (latency_s_ == 0) {
    render(pending_);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    render_requested_ = true;
  }
  wake_.notify_all();
}

bool SimRgbdCamera::delivery_due(double now_s) const {
  // The epsilon absorbs sim time summed from steps landing a hair below stamp + latency.
  return in_flight_ && (now_s >= pending_.stamp_s + latency_s_ - 1e-6 || clock_.would_be_due(now_s));
}

void SimRgbdCamera::wait_for_due_frame(double now_s) {
  if (latency_s_ > 0 && delivery_due(now_s)) wait_rendered();
}

DeviceStatus SimRgbdCamera::read(RgbdFrame& frame) {
  const double now = now_s_();
  auto deliver = [&] {
    if (latency_s_ > 0) wait_rendered();
    std::swap(frame, pending_.frame);  // buffers trade places: no copy, no allocation
    last_T_world_camera_ = pending_.T_world_camera;
    in_flight_ = false;
    ++frames_;
    return true;
  };
  // A frame still in flight when the next one is due (a latency near the period with
  // read times off the frame grid) is delivered a little early, so that one scene and one
  // frame in flight suffice.
  bool delivered = delivery_due(now) && deliver();
  if (clock_.due(now)) {
    capture(now);
    if (latency_s_ == 0) delivered = deliver();
  }
  return delivered ? DeviceStatus::ok : DeviceStatus::no_data;
}

SimLaserScanner::SimLaserScanner(const Scene& scene, const LaserParams& params, TimeSource now_s,
                                 PoseSource T_world_laser, CaptureHook before_capture)
    : scene_(scene),
      renderer_(params),
      now_s_(std::move(now_s)),
      pose_(std::move(T_world_laser)),
      clock_(params.scan_rate_hz),
      before_capture_(std::move(before_capture)) {
  if (!now_s_ || !pose_) throw std::invalid_argument("SimLaserScanner: time and pose sources must be set");
}

DeviceStatus SimLaserScanner::read(LaserScan& scan) {
  const double now = now_s_();
  if (!clock_.due(now)) return DeviceStatus::no_data;
  if (before_capture_) before_capture_();
  last_T_world_laser_ = pose_();
  renderer_.render(scene_, last_T_world_laser_, now, clock_.sample_index(), scan);
  ++scans_;
  return DeviceStatus::ok;
}

}  // namespace cocarry::sim
