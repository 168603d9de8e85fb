#pragma once
// Kinect v1 depth error model (see shared/REFERENCE.md): disparity quantised to
// 1/8 px of the native 640x480 IR camera, axial noise after Nguyen, Izadi & Lovell
// 2012, lateral noise as a jitter of where each pixel's depth is measured (nearest
// traced pixel), no depth outside the valid range,
// at grazing angles, behind depth discontinuities and in projector shadows.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cocarry::sim {

struct KinectParams {
  int width = 160;  // 640x480 or 160x120 (any size that is a multiple of 4 x 2)
  int height = 120;
  // Colour intrinsics at 640x480, scaled by width / 640 for other sizes.
  double fx_640_px = 525.0, fy_640_px = 525.0, cx_640_px = 319.5, cy_640_px = 239.5;
  double baseline_m = 0.075;   // IR camera to projector
  double ir_focal_px = 580.0;  // native IR focal length: sets the disparity scale
  double disparity_step_px = 0.125;
  double min_depth_m = 0.5;
  double max_depth_m = 4.5;
  double max_incidence_rad = 80.0 * std::numbers::pi / 180.0;  // beyond: no return
  // A pixel whose 4-neighbour is nearer by more than this fraction of its depth lies
  // just behind an occluding edge and gets no depth.
  double discontinuity_fraction = 0.05;
  // Projector position in the camera optical frame (x right): 7.5 cm to the side.
  double projector_x_m = 0.075, projector_y_m = 0.0, projector_z_m = 0.0;
  double lateral_sigma_640_px = 0.8;  // Nguyen et al., at normal incidence
  bool noise = true;
  bool shadows = true;
  bool quantise = true;
};

// Axial standard deviation [m] at depth z_m and surface angle theta_rad (angle
// between the viewing ray and the surface normal), Nguyen et al. 2012.
inline double kinect_axial_sigma_m(double z_m, double theta_rad) {
  const double a = theta_rad / (std::numbers::pi / 2 - theta_rad);
  return 0.0012 + 0.0019 * (z_m - 0.4) * (z_m - 0.4) + (0.0001 / std::sqrt(z_m)) * a * a;
}

// Depth after rounding the disparity f b / z to the nearest step.
inline double kinect_quantise_depth_m(double z_m, const KinectParams& p) {
  const double fb = p.ir_focal_px * p.baseline_m;
  // Disparity is positive: truncating d + 0.5 rounds without a libm call.
  const double d = static_cast<double>(static_cast<std::int64_t>(fb / z_m / p.disparity_step_px + 0.5)) *
                   p.disparity_step_px;
  return d > 0 ? fb / d : 0.0;
}

// Spacing of the representable depths near z_m: z^2 step / (f b).
inline double kinect_depth_step_m(double z_m, const KinectParams& p) {
  return z_m * z_m * p.disparity_step_px / (p.ir_focal_px * p.baseline_m);
}

}  // namespace cocarry::sim
