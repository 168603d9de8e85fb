#include "sim/sensors/laser_renderer.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sim/sensors/pixel_noise.hpp"
#include "sim/sensors/scene_internal.hpp"

namespace cocarry::sim {

LaserRenderer::LaserRenderer(const LaserParams& p) : params_(p) {
  if (!(p.angle_increment_rad > 0 && p.angle_max_rad >= p.angle_min_rad))
    throw std::invalid_argument("LaserRenderer: need increment > 0 and angle_max >= angle_min, got " +
                                std::to_string(p.angle_increment_rad) + ", " +
                                std::to_string(p.angle_min_rad) + ".." + std::to_string(p.angle_max_rad));
  if (!(p.range_max_m > p.range_min_m && p.range_min_m >= 0))
    throw std::invalid_argument("LaserRenderer: need 0 <= range_min < range_max, got " +
                                std::to_string(p.range_min_m) + ", " + std::to_string(p.range_max_m));
  beams_ =
      static_cast<int>(std::floor((p.angle_max_rad - p.angle_min_rad) / p.angle_increment_rad + 1e-9)) + 1;
}

void LaserRenderer::render(const Scene& scene, const Eigen::Isometry3d& T_world_laser, double stamp_s,
                           std::uint64_t scan_index, LaserScan& out) const {
  const detail::SceneImpl& s = scene.impl();
  out.stamp_s = stamp_s;
  out.angle_min_rad = params_.angle_min_rad;
  out.angle_increment_rad = params_.angle_increment_rad;
  out.range_min_m = params_.range_min_m;
  out.range_max_m = params_.range_max_m;
  if (out.ranges_m.size() != static_cast<std::size_t>(beams_))
    out.ranges_m.resize(static_cast<std::size_t>(beams_));

  const Eigen::Matrix3f R = T_world_laser.linear().cast<float>();
  const Eigen::Vector3f o = T_world_laser.translation().cast<float>();
  const float tfar = static_cast<float>(params_.range_max_m) * 1.01f;  // noise may bring a far hit in range
  const float inf = std::numeric_limits<float>::infinity();
  const std::uint64_t scan_key = frame_key(params_.seed, scan_index);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[8];
  for (int b0 = 0; b0 < beams_; b0 += 8) {
    for (int k = 0; k < 8; ++k) {
      const int b = b0 + k;
      valid[k] = b < beams_ ? -1 : 0;
      const double a = params_.angle_min_rad + params_.angle_increment_rad * std::min(b, beams_ - 1);
      const Eigen::Vector3f d =
          R * Eigen::Vector3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
      rh.ray.org_x[k] = o.x();
      rh.ray.org_y[k] = o.y();
      rh.ray.org_z[k] = o.z();
      rh.ray.dir_x[k] = d.x();
      rh.ray.dir_y[k] = d.y();
      rh.ray.dir_z[k] = d.z();
      rh.ray.tnear[k] = 0.0f;
      rh.ray.tfar[k] = tfar;
      rh.ray.time[k] = 0.0f;
      rh.ray.mask[k] = params_.ray_mask;
      rh.ray.id[k] = static_cast<unsigned>(k);
      rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect8(valid, s.top, &ctx, &rh);
    for (int k = 0; k < 8 && b0 + k < beams_; ++k) {
      float r = inf;
      if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
        double range = rh.ray.tfar[k];  // unit direction: t is the range
        if (params_.noise)
          range += params_.range_sigma_m *
                   normal_from_key(noise_key(scan_key, static_cast<std::uint64_t>(b0 + k), 0));
        if (range >= params_.range_min_m && range <= params_.range_max_m) r = static_cast<float>(range);
      }
      out.ranges_m[static_cast<std::size_t>(b0 + k)] = r;
    }
  }
}

}  // namespace cocarry::sim
