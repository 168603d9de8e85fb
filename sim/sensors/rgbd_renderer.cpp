#include "sim/sensors/rgbd_renderer.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "sim/sensors/pixel_noise.hpp"
#include "sim/sensors/scene_internal.hpp"
#include "sim/sensors/worker_pool.hpp"

namespace cocarry::sim {

namespace {

// Frames trace 16-wide packets over 4x4 pixel tiles (AVX-512 where the CPU has it;
// Embree emulates the width otherwise); the raw baseline of the benchmark keeps the
// 8-wide 4x2 packets that REFERENCE.md's floor was measured with. Shadow rays go
// 16-wide too: Debian's Embree 3.13 spins in coherent rtcOccluded16 only with
// instanced scenes (AVX-512), and Scene has no instances.
constexpr int kTileW = 4;
constexpr int kTileH = 4;
constexpr int kRawTileH = 2;
constexpr int kTileRowsPerChunk = 1;
constexpr int kRawTileRowsPerChunk = 2;
constexpr int kRowsPerChunk = 4;
constexpr float kShadowTfar = 0.999f;  // stop the projector ray just short of the lit point
constexpr unsigned kInvalid = RTC_INVALID_GEOMETRY_ID;
// Of a pixel's depth: how far a neighbour's point must lie in front of the pixel's
// tangent plane to count as another surface (coplanar triangles differ by rounding).
constexpr float kPlaneTolerance = 1e-4f;

enum PixelState : std::uint8_t { kNoDepth = 0, kCandidate = 1, kShadowed = 2 };

template <class RayN>
void init_ray(RayN& r, int k, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tfar, unsigned mask) {
  r.org_x[k] = o.x();
  r.org_y[k] = o.y();
  r.org_z[k] = o.z();
  r.dir_x[k] = d.x();
  r.dir_y[k] = d.y();
  r.dir_z[k] = d.z();
  r.tnear[k] = 0.0f;
  r.tfar[k] = tfar;
  r.time[k] = 0.0f;
  r.mask[k] = mask;
  r.id[k] = static_cast<unsigned>(k);
  r.flags[k] = 0;
}

RTCIntersectContext coherent_context() {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  return ctx;
}

}  // namespace

struct RgbdRenderer::FrameSetup {
  Eigen::Matrix3f R_world_camera;
  Eigen::Vector3f origin_world;
  Eigen::Vector3f projector_world;
  double stamp_s = 0;
  std::uint64_t frame_index = 0;
  std::uint64_t frame_noise_key = 0;
  float fb_per_step = 0;  // ir focal * baseline / disparity step [m]
  float cos_max_incidence = 0;
  // Projector-ray culling (cast_projector_rays); lengths in normalised image units.
  bool cull_projector_rays = false;
  float projector_b_m = 0;  // projector x in the camera frame
  float cull_margin = 0;    // just under one pixel
  float cull_edge = 0;      // a_p at or beyond which the segment leaves the image too far out
  // Every candidate faces the projector too (its incidence limit leaves room for the
  // baseline's angle at the minimum depth): no test for surfaces facing away.
  bool projector_sees_candidates = false;
};

CameraIntrinsics kinect_intrinsics(const KinectParams& p) {
  CameraIntrinsics k;
  k.width = p.width;
  k.height = p.height;
  const double s = static_cast<double>(p.width) / 640.0;
  k.fx = p.fx_640_px * s;
  k.fy = p.fy_640_px * s;
  // Scale about pixel corners: pixel centres sit at integer coordinates.
  k.cx = (p.cx_640_px + 0.5) * s - 0.5;
  k.cy = (p.cy_640_px + 0.5) * s - 0.5;
  return k;
}

RgbdRenderer::RgbdRenderer(const RgbdRendererParams& params) : params_(params) {
  const KinectParams& k = params.kinect;
  if (k.width <= 0 || k.height <= 0 || k.width % kTileW != 0 || k.height % kTileH != 0)
    throw std::invalid_argument("RgbdRenderer: size must be a positive multiple of 4x4, got " +
                                std::to_string(k.width) + "x" + std::to_string(k.height));
  if (!(k.min_depth_m > 0 && k.max_depth_m > k.min_depth_m))
    throw std::invalid_argument("RgbdRenderer: need 0 < min_depth_m < max_depth_m, got " +
                                std::to_string(k.min_depth_m) + ", " + std::to_string(k.max_depth_m));
  if (!(k.baseline_m > 0 && k.ir_focal_px > 0 && k.disparity_step_px > 0))
    throw std::invalid_argument(
        "RgbdRenderer: baseline, IR focal length and disparity step must be positive");
  if (params.threads < 1)
    throw std::invalid_argument("RgbdRenderer: threads must be >= 1, got " + std::to_string(params.threads));
  intrinsics_ = kinect_intrinsics(k);
  pool_ = std::make_unique<WorkerPool>(params.threads);
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  ideal_depth_m_.assign(n, 0.0f);
  cos_incidence_.assign(n, 0.0f);
  candidate_hit_.assign(n, HitId{});
  projector_x_.assign(n, 0.0f);
  state_.assign(n, kNoDepth);
  ray_x_.resize(static_cast<std::size_t>(k.width));
  ray_y_.resize(static_cast<std::size_t>(k.height));
  for (int x = 0; x < k.width; ++x)
    ray_x_[static_cast<std::size_t>(x)] = static_cast<float>((x - intrinsics_.cx) / intrinsics_.fx);
  for (int y = 0; y < k.height; ++y)
    ray_y_[static_cast<std::size_t>(y)] = static_cast<float>((y - intrinsics_.cy) / intrinsics_.fy);
  inv_ray_norm_.resize(n);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const double rx = ray_x_[static_cast<std::size_t>(x)], ry = ray_y_[static_cast<std::size_t>(y)];
      inv_ray_norm_[static_cast<std::size_t>(y * k.width + x)] =
          static_cast<float>(1.0 / std::sqrt(rx * rx + ry * ry + 1.0));
    }
  const double sigma_px = k.lateral_sigma_640_px * k.width / 640.0;
  lateral_ = k.noise && sigma_px > 0;
  lateral_offset_ = RoundedGaussianOffset(sigma_px);
  // Both offsets 0 in at least 90 % of the pixels: a branch on that is well predicted.
  const double p_zero = static_cast<double>(lateral_offset_.zero_width()) / 65536.0;
  lateral_mostly_zero_ = p_zero * p_zero >= 0.9;
  // Depth of each disparity step count, the same float division as the fallback in
  // finish_row, down to half the minimum depth (noise rarely reaches below).
  const float fb_per_step = static_cast<float>(k.ir_focal_px * k.baseline_m / k.disparity_step_px);
  step_depth_m_.resize(static_cast<std::size_t>(fb_per_step / (0.5 * k.min_depth_m)) + 2);
  step_depth_m_[0] = 0.0f;
  for (std::size_t i = 1; i < step_depth_m_.size(); ++i)
    step_depth_m_[i] = fb_per_step / static_cast<float>(i);
  // theta^2 / (pi/2 - theta)^2 of Nguyen's model, tabulated over cos(theta); the
  // grazing limit keeps theta well below pi/2.
  incidence_term_.resize(kIncidenceLutMax + 1);
  for (int i = 0; i <= kIncidenceLutMax; ++i) {
    const double theta = std::acos(std::max(static_cast<double>(i) / kIncidenceLutMax, std::cos(1.55)));
    const double a = theta / (std::numbers::pi / 2 - theta);
    incidence_term_[static_cast<std::size_t>(i)] = static_cast<float>(a * a);
  }
}

RgbdRenderer::~RgbdRenderer() = default;

int RgbdRenderer::threads() const { return pool_->threads(); }

std::size_t RgbdRenderer::trace_tile_row(const Scene& scene, const FrameSetup& f, int tile_row,
                                         RgbdFrame& out) {
  const detail::SceneImpl& s = scene.impl();
  const KinectParams& kp = params_.kinect;
  const int w = kp.width;
  const float min_z = static_cast<float>(kp.min_depth_m), max_z = static_cast<float>(kp.max_depth_m);
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, 0.2f, 1.0f).normalized();
  RTCIntersectContext ctx = coherent_context();
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  int index[16];
  // Origin, mask and the like are the same for every camera ray; Embree writes only
  // tfar and the hit fields back.
  for (int k = 0; k < 16; ++k) {
    init_ray(rh.ray, k, f.origin_world, f.R_world_camera.col(2), 0.0f, params_.ray_mask);
    valid[k] = -1;
  }
  for (int tx = 0; tx < w / kTileW; ++tx) {
    for (int k = 0; k < 16; ++k) {
      const int x = tx * kTileW + (k & 3), y = tile_row * kTileH + (k >> 2);
      index[k] = y * w + x;
      const float rx = ray_x_[static_cast<std::size_t>(x)], ry = ray_y_[static_cast<std::size_t>(y)];
      // Direction with unit z in the camera frame, so the hit distance t is the depth.
      const Eigen::Vector3f d = f.R_world_camera * Eigen::Vector3f(rx, ry, 1.0f);
      rh.ray.dir_x[k] = d.x();
      rh.ray.dir_y[k] = d.y();
      rh.ray.dir_z[k] = d.z();
      rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
      rh.hit.geomID[k] = kInvalid;
      rh.hit.instID[0][k] = kInvalid;
    }
    rtcIntersect16(valid, s.top, &ctx, &rh);
    // The surface of each lane's hit (a lookup per triangle), then the shading of all
    // 16 lanes in plain float arrays (vectorised), then the stores.
    alignas(64) float nx[16], ny[16], nz[16], albedo_r[16], albedo_g[16], albedo_b[16], inv_norm[16];
    for (int k = 0; k < 16; ++k) {
      inv_norm[k] = inv_ray_norm_[static_cast<std::size_t>(index[k])];
      if (rh.hit.geomID[k] == kInvalid) {
        nx[k] = ny[k] = nz[k] = albedo_r[k] = albedo_g[k] = albedo_b[k] = 0.0f;
        continue;
      }
      const detail::SurfaceSample surf =
          detail::surface_at(s, rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]);
      nx[k] = surf.normal_world.x();
      ny[k] = surf.normal_world.y();
      nz[k] = surf.normal_world.z();
      albedo_r[k] = static_cast<float>(surf.albedo.r);
      albedo_g[k] = static_cast<float>(surf.albedo.g);
      albedo_b[k] = static_cast<float>(surf.albedo.b);
    }
    alignas(64) float cos_i[16], red[16], green[16], blue[16];
    for (int k = 0; k < 16; ++k) {
      const float dn = nx[k] * rh.ray.dir_x[k] + ny[k] * rh.ray.dir_y[k] + nz[k] * rh.ray.dir_z[k];
      cos_i[k] = std::abs(dn) * inv_norm[k];
      // Simple shading: ambient, a fixed light from above and a head lamp term.
      const float shade = 0.35f +
                          0.35f * std::abs(nx[k] * light.x() + ny[k] * light.y() + nz[k] * light.z()) +
                          0.3f * cos_i[k];
      red[k] = albedo_r[k] * shade;
      green[k] = albedo_g[k] * shade;
      blue[k] = albedo_b[k] * shade;
    }
    for (int k = 0; k < 16; ++k) {
      const auto idx = static_cast<std::size_t>(index[k]);
      std::uint8_t* rgb = out.rgb.data() + 3 * idx;
      rgb[0] = static_cast<std::uint8_t>(red[k]);
      rgb[1] = static_cast<std::uint8_t>(green[k]);
      rgb[2] = static_cast<std::uint8_t>(blue[k]);
      if (rh.hit.geomID[k] == kInvalid) {
        ideal_depth_m_[idx] = 0.0f;
        state_[idx] = kNoDepth;
        continue;
      }
      const float z = rh.ray.tfar[k];
      ideal_depth_m_[idx] = z;
      cos_incidence_[idx] = cos_i[k];
      const bool candidate = z >= min_z && z <= max_z && cos_i[k] >= f.cos_max_incidence;
      state_[idx] = candidate ? kCandidate : kNoDepth;
      // For the projector culling's plane test, which needs a normal now and then.
      if (candidate) candidate_hit_[idx] = {rh.hit.geomID[k], rh.hit.primID[k]};
    }
  }
  return kp.shadows ? cast_projector_rays(scene, f, tile_row) : 0;
}

// The world normal of a candidate's hit turned into the camera frame, toward the camera:
// what the shading saw (the same expressions, so the same floats).
Eigen::Vector3f RgbdRenderer::normal_toward_camera(const detail::SceneImpl& s, const FrameSetup& f, HitId hit,
                                                   float rx, float ry) const {
  const detail::PartRecord& part = *s.triangle_parts[hit.geom][hit.prim];
  const Eigen::Vector3f n = detail::world_normal(part, hit.prim - part.first_tri);
  const Eigen::Vector3f d = f.R_world_camera * Eigen::Vector3f(rx, ry, 1.0f);
  const float dn = n.x() * d.x() + n.y() * d.y() + n.z() * d.z();
  const Eigen::Vector3f n_camera = f.R_world_camera.transpose() * n;
  return dn > 0.0f ? Eigen::Vector3f(-n_camera) : n_camera;
}

// Projector rays of a tile row's candidates, 16 to a packet, only where a shadow is
// possible. The projector sits at x = b in the camera frame, so the segment from a lit
// point P to it stays in P's image row (the epipolar line), right of P, and all of it
// has P's projector coordinate a_p = x/z - b/z (normalised image units). The camera
// ray through any column the segment crosses inside an occluder hits that occluder or
// something nearer, whose a_p is then <= P's. An occluder can be crossed between two
// pixel rays, so every pixel counts with a margin of (just under) a pixel: P needs a ray
// when some traced pixel right of it has a_p <= P's + 1 px. Of the two nearest pixels
// only those in front of P's tangent plane count (P's own plane cannot
// shadow it; without that test every surface whose depth falls to the right would be
// cast). Missed are occluders no pixel ray hits at all (thinner than a pixel), and
// those outside the field of view: pixels whose segment leaves the image farther than
// projector_cull_near_m from the camera are always cast, as are pixels that face away
// from the projector.
std::size_t RgbdRenderer::cast_projector_rays(const Scene& scene, const FrameSetup& f, int tile_row) {
  const detail::SceneImpl& s = scene.impl();
  const int w = params_.kinect.width;
  RTCIntersectContext ctx = coherent_context();
  alignas(64) RTCRay16 shadow;
  // Lanes that are not cast still hold a finite ray: Embree's coherent packet
  // traversal reads all lanes.
  for (int k = 0; k < 16; ++k)
    init_ray(shadow, k, f.projector_world, f.R_world_camera.col(2), kShadowTfar, params_.ray_mask);
  alignas(64) int valid[16];
  std::size_t index[16];
  int lanes = 0;
  std::size_t cast_rays = 0;
  const auto cast = [&] {
    cast_rays += static_cast<std::size_t>(lanes);
    for (int k = lanes; k < 16; ++k) valid[k] = 0;
    rtcOccluded16(valid, s.top, &ctx, &shadow);
    for (int k = 0; k < lanes; ++k) {
      if (shadow.tfar[k] < 0.0f) state_[index[k]] = kShadowed;
      shadow.tfar[k] = kShadowTfar;  // an occluded lane holds -inf
    }
    lanes = 0;
  };
  const float b = f.projector_b_m;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  for (int y = tile_row * kTileH; y < (tile_row + 1) * kTileH; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const float ry = ray_y_[static_cast<std::size_t>(y)];
    // The row's a_p first (a loop the compiler vectorises; nothing hit: +inf).
    float* ap_row = projector_x_.data() + row;
    for (int x = 0; x < w; ++x) {
      const float z = ideal_depth_m_[row + static_cast<std::size_t>(x)];
      const float a = ray_x_[static_cast<std::size_t>(x)] - b / (z > 0.0f ? z : 1.0f);
      ap_row[x] = z > 0.0f ? a : kInf;
    }
    // a_p of the pixels one and two columns right (inf: nothing hit or off the image),
    // and the least a_p three or more columns right.
    float ap1 = kInf, ap2 = kInf, min_ap3 = kInf;
    for (int x = w - 1; x >= 0; --x) {
      const std::size_t idx = row + static_cast<std::size_t>(x);
      const float ap = ap_row[x];
      if (state_[idx] == kCandidate) {
        bool needed = !f.cull_projector_rays || ap >= f.cull_edge || min_ap3 <= ap + f.cull_margin;
        if (!needed) {
          // P and its tangent plane n.(X - P) = 0, n toward the camera (looked up once,
          // when first needed).
          const float z = ideal_depth_m_[idx], rx = ray_x_[static_cast<std::size_t>(x)];
          const Eigen::Vector3f p(z * rx, z * ry, z);
          Eigen::Vector3f n;
          bool have_normal = false;
          const auto normal = [&]() -> const Eigen::Vector3f& {
            if (!have_normal) n = normal_toward_camera(s, f, candidate_hit_[idx], rx, ry);
            have_normal = true;
            return n;
          };
          if (!f.projector_sees_candidates) {
            normal();
            needed = n.x() * (b - p.x()) - n.y() * p.y() - n.z() * p.z() <= 0.0f;  // faces away
          }
          const auto occludes = [&](float ap_k, int k) {
            if (ap_k > ap + f.cull_margin) return false;
            const float zk = ideal_depth_m_[idx + static_cast<std::size_t>(k)];
            const Eigen::Vector3f q(zk * ray_x_[static_cast<std::size_t>(x + k)], zk * ry, zk);
            return normal().dot(q - p) > kPlaneTolerance * z;
          };
          needed = needed || occludes(ap1, 1) || occludes(ap2, 2);
        }
        if (needed) {
          const float z = ideal_depth_m_[idx], rx = ray_x_[static_cast<std::size_t>(x)];
          const Eigen::Vector3f hit = f.origin_world + z * (f.R_world_camera * Eigen::Vector3f(rx, ry, 1.0f));
          init_ray(shadow, lanes, f.projector_world, hit - f.projector_world, kShadowTfar, params_.ray_mask);
          valid[lanes] = -1;
          index[lanes] = idx;
          if (++lanes == 16) cast();
        }
      }
      min_ap3 = std::min(min_ap3, ap2);
      ap2 = ap1;
      ap1 = ap;
    }
  }
  if (lanes > 0) cast();
  return cast_rays;
}

void RgbdRenderer::finish_row(const FrameSetup& f, int y, RgbdFrame& out) {
  const KinectParams& kp = params_.kinect;
  const int w = kp.width, h = kp.height;
  const float frac = static_cast<float>(kp.discontinuity_fraction);
  for (int x = 0; x < w; ++x) {
    const std::size_t idx = static_cast<std::size_t>(y * w + x);
    float& out_z = out.depth_m[idx];
    out_z = 0.0f;
    std::size_t src = idx;
    int sx = x, sy = y;
    if (lateral_) {
      // Lateral noise: the pixel reports the depth measured at a jittered image
      // position, rounded to the nearest traced pixel, so depth edges wander while the
      // colour image stays put. The rounded Gaussian offset comes straight from 16-bit
      // uniforms (no float maths).
      const std::uint64_t key = noise_key(f.frame_noise_key, idx, 0);
      const auto ux = static_cast<std::uint32_t>(key & 0xffff),
                 uy = static_cast<std::uint32_t>((key >> 16) & 0xffff);
      // Offset 0 on both axes (most pixels when sigma is well under a pixel, as at
      // 160x120): the same result without the table.
      const std::uint32_t zero_from = lateral_offset_.zero_from(), zero_width = lateral_offset_.zero_width();
      if (!lateral_mostly_zero_ || ux - zero_from >= zero_width || uy - zero_from >= zero_width) {
        const int dx = lateral_offset_(ux), dy = lateral_offset_(uy);
        sx = std::clamp(x + dx, 0, w - 1);
        sy = std::clamp(y + dy, 0, h - 1);
        src = static_cast<std::size_t>(sy * w + sx);
      }
    }
    if (state_[src] != kCandidate) continue;
    const float z = ideal_depth_m_[src];
    // Behind an occluding edge: some 4-neighbour is markedly nearer.
    const float limit = z * (1.0f - frac);
    const auto nearer = [&](std::size_t n) {
      const float zn = ideal_depth_m_[n];
      return zn > 0.0f && zn < limit;
    };
    if ((sx > 0 && nearer(src - 1)) || (sx + 1 < w && nearer(src + 1)) ||
        (sy > 0 && nearer(src - static_cast<std::size_t>(w))) ||
        (sy + 1 < h && nearer(src + static_cast<std::size_t>(w))))
      continue;
    float zm = z;
    if (kp.noise) {
      // kinect_axial_sigma_m with the incidence term from a table over cos(theta).
      const float ci = std::min(1.0f, cos_incidence_[src]);
      const float angle_term = incidence_term_[static_cast<std::size_t>(ci * kIncidenceLutMax + 0.5f)];
      const float dz = z - 0.4f;
      const float sigma = 0.0012f + 0.0019f * dz * dz + 0.0001f / std::sqrt(z) * angle_term;
      zm += sigma * normal_from_key(noise_key(f.frame_noise_key, idx, 1));
    }
    if (kp.quantise) {
      // kinect_quantise_depth_m in float: disparity in steps, rounded (positive, so
      // truncating d + 0.5 rounds), back to depth.
      const int steps = static_cast<int>(f.fb_per_step / zm + 0.5f);
      zm = static_cast<std::size_t>(steps) < step_depth_m_.size()
               ? step_depth_m_[static_cast<std::size_t>(steps)]
           : steps > 0 ? f.fb_per_step / static_cast<float>(steps)
                       : 0.0f;
    }
    out_z = zm;
  }
}

void RgbdRenderer::render(const Scene& scene, const Eigen::Isometry3d& T_world_camera, double stamp_s,
                          std::uint64_t frame_index, RgbdFrame& out) {
  const KinectParams& kp = params_.kinect;
  const std::size_t n = static_cast<std::size_t>(kp.width) * static_cast<std::size_t>(kp.height);
  out.stamp_s = stamp_s;
  out.intrinsics = intrinsics_;
  if (out.rgb.size() != 3 * n) out.rgb.resize(3 * n);
  if (out.depth_m.size() != n) out.depth_m.resize(n);

  FrameSetup f;
  f.R_world_camera = T_world_camera.linear().cast<float>();
  f.origin_world = T_world_camera.translation().cast<float>();
  f.projector_world =
      (T_world_camera * Eigen::Vector3d(kp.projector_x_m, kp.projector_y_m, kp.projector_z_m)).cast<float>();
  f.stamp_s = stamp_s;
  f.frame_index = frame_index;
  f.frame_noise_key = frame_key(params_.seed, frame_index);
  f.fb_per_step = static_cast<float>(kp.ir_focal_px * kp.baseline_m / kp.disparity_step_px);
  f.cos_max_incidence = static_cast<float>(std::cos(kp.max_incidence_rad));
  f.projector_b_m = static_cast<float>(kp.projector_x_m);
  f.cull_projector_rays =
      params_.cull_projector_rays && kp.projector_x_m > 0 && kp.projector_y_m == 0 && kp.projector_z_m == 0;
  // Just under a pixel: a neighbour at the same depth (ap one pixel up) is not tested.
  f.cull_margin = static_cast<float>(0.999 / intrinsics_.fx);
  f.projector_sees_candidates =
      kp.max_incidence_rad + std::asin(std::min(1.0, std::abs(kp.projector_x_m) / kp.min_depth_m)) <
      std::numbers::pi / 2;
  const double right_edge = (kp.width - 0.5 - intrinsics_.cx) / intrinsics_.fx;
  f.cull_edge = static_cast<float>(right_edge - kp.projector_x_m / params_.projector_cull_near_m);

  const int tile_rows = kp.height / kTileH;
  const int height = kp.height;
  // Two passes: the edge test needs the neighbours' depth, which other workers trace.
  std::atomic<std::size_t> projector_rays{0};
  auto trace = [&](int chunk) {
    const int c = chunk * kTileRowsPerChunk;
    std::size_t n = 0;
    for (int r = c; r < std::min(c + kTileRowsPerChunk, tile_rows); ++r)
      n += trace_tile_row(scene, f, r, out);
    projector_rays.fetch_add(n, std::memory_order_relaxed);
  };
  pool_->run((tile_rows + kTileRowsPerChunk - 1) / kTileRowsPerChunk, trace);
  auto finish = [&](int chunk) {
    const int c = chunk * kRowsPerChunk;
    for (int y = c; y < std::min(c + kRowsPerChunk, height); ++y) finish_row(f, y, out);
  };
  pool_->run((height + kRowsPerChunk - 1) / kRowsPerChunk, finish);
  last_projector_rays_ = projector_rays.load();
}

void RgbdRenderer::raw_tile_row(const Scene& scene, const FrameSetup& f, int tile_row,
                                RawPacketCount& count) {
  const detail::SceneImpl& s = scene.impl();
  const KinectParams& kp = params_.kinect;
  const float min_z = static_cast<float>(kp.min_depth_m), max_z = static_cast<float>(kp.max_depth_m);
  RTCIntersectContext ctx = coherent_context();
  alignas(32) RTCRayHit8 rh;
  alignas(32) RTCRay8 shadow;
  alignas(32) int valid[8];
  alignas(32) int shadow_valid[8];
  for (int tx = 0; tx < kp.width / kTileW; ++tx) {
    for (int k = 0; k < 8; ++k) {
      const int x = tx * kTileW + (k & 3), y = tile_row * kRawTileH + (k >> 2);
      const Eigen::Vector3f d = f.R_world_camera * Eigen::Vector3f(ray_x_[static_cast<std::size_t>(x)],
                                                                   ray_y_[static_cast<std::size_t>(y)], 1.0f);
      init_ray(rh.ray, k, f.origin_world, d, std::numeric_limits<float>::infinity(), params_.ray_mask);
      rh.hit.geomID[k] = kInvalid;
      rh.hit.instID[0][k] = kInvalid;
      valid[k] = -1;
    }
    rtcIntersect8(valid, s.top, &ctx, &rh);
    bool any = false;
    for (int k = 0; k < 8; ++k) {
      shadow_valid[k] = 0;
      if (rh.hit.geomID[k] == kInvalid) continue;
      ++count.camera_hits;
      const float z = rh.ray.tfar[k];
      if (z < min_z || z > max_z) continue;
      const Eigen::Vector3f d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
      const Eigen::Vector3f hit = f.origin_world + z * d;
      init_ray(shadow, k, f.projector_world, hit - f.projector_world, kShadowTfar, params_.ray_mask);
      shadow_valid[k] = -1;
      ++count.projector_rays;
      any = true;
    }
    count.camera_rays += 8;
    if (any) rtcOccluded8(shadow_valid, s.top, &ctx, &shadow);
  }
}

RgbdRenderer::RawPacketCount RgbdRenderer::cast_raw_packets(const Scene& scene,
                                                            const Eigen::Isometry3d& T_world_camera) {
  const KinectParams& kp = params_.kinect;
  FrameSetup f;
  f.R_world_camera = T_world_camera.linear().cast<float>();
  f.origin_world = T_world_camera.translation().cast<float>();
  f.projector_world =
      (T_world_camera * Eigen::Vector3d(kp.projector_x_m, kp.projector_y_m, kp.projector_z_m)).cast<float>();
  const int tile_rows = kp.height / kRawTileH;
  std::atomic<std::size_t> camera_rays{0}, camera_hits{0}, projector_rays{0};
  auto job = [&](int chunk) {
    RawPacketCount n;
    const int c = chunk * kRawTileRowsPerChunk;
    for (int r = c; r < std::min(c + kRawTileRowsPerChunk, tile_rows); ++r) raw_tile_row(scene, f, r, n);
    camera_rays.fetch_add(n.camera_rays, std::memory_order_relaxed);
    camera_hits.fetch_add(n.camera_hits, std::memory_order_relaxed);
    projector_rays.fetch_add(n.projector_rays, std::memory_order_relaxed);
  };
  pool_->run((tile_rows + kRawTileRowsPerChunk - 1) / kRawTileRowsPerChunk, job);
  return {camera_rays.load(), camera_hits.load(), projector_rays.load()};
}

}  // namespace cocarry::sim
