#pragma once
// Ray-cast Kinect v1: registered colour and depth of a Scene, with the error model of
// kinect_model.hpp. Primary rays go in 16-wide coherent packets over 4x4 pixel tiles,
// then rays toward the IR projector, 16 to a packet, from the pixels whose depth row
// admits a shadow; then a second pass removes pixels behind depth edges and adds noise
// and quantisation. Noise is a pure
// function of (seed, frame_index, pixel), so frames do not depend on thread count.
// One renderer renders one frame at a time (it owns its workspace and worker threads);
// use one renderer per camera.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "sim/sensors/kinect_model.hpp"
#include "sim/sensors/pixel_noise.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {

struct RgbdRendererParams {
  KinectParams kinect;
  int threads = 2;  // counting the calling thread
  std::uint64_t seed = 1;
  std::uint32_t ray_mask = kRayMaskCamera;  // bodies this camera sees
  // Cast a projector ray only where the depth row admits a shadow (rgbd_renderer.cpp,
  // cast_projector_row); the frame is the same but for occluders narrower than about
  // a pixel. false casts one per candidate pixel.
  bool cull_projector_rays = true;
  // Occluders outside the field of view that are nearer the camera than this [m] are
  // not sought (pixels whose projector segment leaves the image farther out are cast).
  double projector_cull_near_m = 0.5;
};

// Kinect intrinsics for a resolution: the 640x480 values scaled by width / 640.
CameraIntrinsics kinect_intrinsics(const KinectParams& params);

class WorkerPool;

class RgbdRenderer {
 public:
  explicit RgbdRenderer(const RgbdRendererParams& params);  // throws on bad sizes or ranges
  ~RgbdRenderer();
  RgbdRenderer(const RgbdRenderer&) = delete;
  RgbdRenderer& operator=(const RgbdRenderer&) = delete;

  // Renders the committed scene seen from T_world_camera (optical frame: x right,
  // y down, z forward). The pose is not stored in the frame: it stays with the caller
  // as ground truth. `out` is resized on first use only.
  void render(const Scene& scene, const Eigen::Isometry3d& T_world_camera, double stamp_s,
              std::uint64_t frame_index, RgbdFrame& out);

  // The Embree work alone, for benchmarks: the same camera rays and projector rays
  // toward every hit in range, as 8-wide coherent packets
  // on the same threads, with no shading, noise or output.
  struct RawPacketCount {
    std::size_t camera_rays = 0, camera_hits = 0, projector_rays = 0;
  };
  RawPacketCount cast_raw_packets(const Scene& scene, const Eigen::Isometry3d& T_world_camera);

  // Projector rays the last render() cast (after culling).
  std::size_t last_projector_rays() const { return last_projector_rays_; }

  const RgbdRendererParams& params() const { return params_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  int threads() const;

 private:
  struct FrameSetup;
  struct HitId {  // Embree's geometry and primitive ids of a hit
    unsigned geom = 0, prim = 0;
  };
  // Both return the number of projector rays cast.
  std::size_t trace_tile_row(const Scene& scene, const FrameSetup& f, int tile_row, RgbdFrame& out);
  std::size_t cast_projector_rays(const Scene& scene, const FrameSetup& f, int tile_row);
  Eigen::Vector3f normal_toward_camera(const detail::SceneImpl& s, const FrameSetup& f, HitId hit, float rx,
                                       float ry) const;
  void finish_row(const FrameSetup& f, int row, RgbdFrame& out);
  void raw_tile_row(const Scene& scene, const FrameSetup& f, int tile_row, RawPacketCount& count);

  RgbdRendererParams params_;
  CameraIntrinsics intrinsics_;
  std::unique_ptr<WorkerPool> pool_;
  // Workspace, one entry per pixel, sized once.
  std::vector<float> ideal_depth_m_;  // 0 = no surface
  std::vector<float> cos_incidence_;
  std::vector<HitId> candidate_hit_;  // Embree's ids of each candidate pixel's hit
  std::vector<float> projector_x_;    // a_p (cast_projector_rays) of the surface hit; +inf: none
  std::vector<std::uint8_t> state_;   // 0 = no depth, 1 = candidate, 2 = projector shadow
  std::vector<float> ray_x_, ray_y_;  // normalised image coordinates per column / row
  std::vector<float> inv_ray_norm_;   // per pixel: 1 / |(x, y, 1)| of its ray
  bool lateral_ = false;
  bool lateral_mostly_zero_ = false;  // sigma well under a pixel: offset 0 on most pixels
  RoundedGaussianOffset lateral_offset_;
  static constexpr int kIncidenceLutMax = 1024;
  std::vector<float> incidence_term_;  // indexed by round(cos(theta) * kIncidenceLutMax)
  std::vector<float> step_depth_m_;    // quantised depth by disparity step count
  std::size_t last_projector_rays_ = 0;
};

}  // namespace cocarry::sim
