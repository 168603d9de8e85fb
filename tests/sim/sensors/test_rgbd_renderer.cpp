#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <vector>

#include "sim/sensors/mesh.hpp"
#include "sim/sensors/pixel_noise.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {
namespace {

// Camera at the origin of the world looking along world +z (optical frame = world).
const Eigen::Isometry3d kCameraAtOrigin = Eigen::Isometry3d::Identity();

// A big wall facing the camera at depth z_m (plane z = z_m).
Scene plane_scene(double z_m, Rgb8 color = {200, 200, 200}) {
  Scene scene;
  Mesh wall = make_quad(-20, -20, 20, 20, color);
  scene.add_static(wall, Eigen::Isometry3d(Eigen::Translation3d(0, 0, z_m)));
  scene.commit();
  return scene;
}

RgbdRendererParams params(int w, int h, bool noise, bool shadows, std::uint64_t seed = 7, int threads = 1) {
  RgbdRendererParams p;
  p.kinect.width = w;
  p.kinect.height = h;
  p.kinect.noise = noise;
  p.kinect.shadows = shadows;
  p.seed = seed;
  p.threads = threads;
  return p;
}

struct Stats {
  double mean = 0, stddev = 0;
  int valid = 0;
};

Stats depth_stats(const RgbdFrame& f) {
  Stats s;
  double sum = 0, sum2 = 0;
  for (float z : f.depth_m)
    if (z > 0) {
      sum += z;
      sum2 += double(z) * z;
      ++s.valid;
    }
  s.mean = sum / s.valid;
  s.stddev = std::sqrt(std::max(0.0, sum2 / s.valid - s.mean * s.mean));
  return s;
}

TEST(KinectIntrinsics, ScaledFrom640) {
  KinectParams k;
  k.width = 160;
  k.height = 120;
  const CameraIntrinsics i = kinect_intrinsics(k);
  EXPECT_DOUBLE_EQ(i.fx, 131.25);
  EXPECT_DOUBLE_EQ(i.cx, 79.5);
  EXPECT_DOUBLE_EQ(i.cy, 59.5);
  k.width = 640;
  k.height = 480;
  EXPECT_DOUBLE_EQ(kinect_intrinsics(k).cx, 319.5);
}

TEST(RgbdRenderer, RejectsSizeThatIsNotTiled) {
  EXPECT_THROW(RgbdRenderer(params(162, 120, false, false)), std::invalid_argument);
}

TEST(RgbdRenderer, NoiselessPlaneDepthIsQuantisedTrueDepth) {
  const double z = 2.0;
  Scene scene = plane_scene(z);
  RgbdRenderer r(params(160, 120, false, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 1.5, 0, f);
  EXPECT_EQ(f.stamp_s, 1.5);
  ASSERT_EQ(f.depth_m.size(), 160u * 120u);
  const KinectParams& k = r.params().kinect;
  const double step = kinect_depth_step_m(z, k);
  for (float d : f.depth_m) {
    ASSERT_GT(d, 0.0f);
    EXPECT_NEAR(d, z, 0.5 * step + 1e-4);
  }
}

TEST(RgbdRenderer, NoisyPlaneMeanWithinModelBound) {
  for (double z : {1.0, 2.0, 3.5}) {
    Scene scene = plane_scene(z);
    RgbdRenderer r(params(160, 120, true, false));
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 3, f);
    const Stats s = depth_stats(f);
    ASSERT_EQ(s.valid, 160 * 120);
    const double sigma = kinect_axial_sigma_m(z, 0.0);
    const double step = kinect_depth_step_m(z, r.params().kinect);
    // Mean: within 4 standard errors plus half a quantisation step of the truth.
    EXPECT_NEAR(s.mean, z, 4 * std::hypot(sigma, step / std::sqrt(12.0)) / std::sqrt(s.valid) + 0.5 * step)
        << "z = " << z;
  }
}

TEST(RgbdRenderer, QuantisationStepsHaveTheModelSize) {
  for (double z : {1.0, 2.5, 4.0}) {
    Scene scene = plane_scene(z);
    RgbdRenderer r(params(160, 120, true, false));
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 1, f);
    std::set<float> levels(f.depth_m.begin(), f.depth_m.end());
    ASSERT_GE(levels.size(), 3u) << "noise should spread depth over several levels at z = " << z;
    // Adjacent levels near z must be one disparity step apart: z^2 / (8 f b).
    const double expected = kinect_depth_step_m(z, r.params().kinect);
    std::vector<float> v(levels.begin(), levels.end());
    for (std::size_t i = 1; i < v.size(); ++i) {
      const double mid = 0.5 * (v[i] + v[i - 1]);
      if (std::abs(mid - z) > 3 * expected) continue;
      EXPECT_NEAR(v[i] - v[i - 1], kinect_depth_step_m(mid, r.params().kinect), 0.02 * expected)
          << "z = " << z << " between " << v[i - 1] << " and " << v[i];
    }
  }
}

TEST(RgbdRenderer, NoiseGrowsWithDistanceAsTheModelSays) {
  std::vector<double> measured;
  for (double z : {1.0, 2.0, 3.0, 4.0}) {
    Scene scene = plane_scene(z);
    RgbdRendererParams p = params(160, 120, true, false);
    p.kinect.quantise = false;  // compare the axial noise alone
    RgbdRenderer r(p);
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 5, f);
    const Stats s = depth_stats(f);
    const double model = kinect_axial_sigma_m(z, 0.0);
    EXPECT_NEAR(s.stddev, model, 0.06 * model) << "z = " << z;
    measured.push_back(s.stddev);
  }
  for (std::size_t i = 1; i < measured.size(); ++i) EXPECT_GT(measured[i], measured[i - 1]);
  // With quantisation the spread still covers the noise and stays near
  // sqrt(sigma^2 + step^2 / 12).
  const double z = 4.0;
  Scene scene = plane_scene(z);
  RgbdRenderer r(params(160, 120, true, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 5, f);
  const double expect =
      std::hypot(kinect_axial_sigma_m(z, 0), kinect_depth_step_m(z, r.params().kinect) / std::sqrt(12.0));
  EXPECT_NEAR(depth_stats(f).stddev, expect, 0.15 * expect);
}

// Depth of the plane through (0, 0, z0) tilted by alpha about the camera's x axis,
// along the ray of pixel (u, v).
double tilted_plane_depth(const CameraIntrinsics& in, double z0, double alpha, int u, int v) {
  const Eigen::Vector3d n = Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d d((u - in.cx) / in.fx, (v - in.cy) / in.fy, 1.0);
  return n.dot(Eigen::Vector3d(0, 0, z0)) / n.dot(d);
}

TEST(RgbdRenderer, AxialNoiseGrowsWithIncidenceAsTheModelSays) {
  const double z0 = 1.5;
  std::vector<double> spread;
  for (double alpha_deg : {0.0, 70.0}) {
    const double alpha = alpha_deg * std::numbers::pi / 180.0;
    Scene scene;
    Eigen::Isometry3d T(Eigen::Translation3d(0, 0, z0));
    T.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
    scene.add_static(make_quad(-3, -3, 3, 3, {200, 200, 200}), T);
    scene.commit();
    RgbdRendererParams p = params(160, 120, true, false);
    p.kinect.quantise = false;
    p.kinect.lateral_sigma_640_px = 0.0;  // axial noise alone
    RgbdRenderer r(p);
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 11, f);
    const auto& in = r.intrinsics();
    const Eigen::Vector3d n = Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ();
    double sum2_normalised = 0, sum2 = 0;
    int count = 0;
    for (int v = 40; v < 80; ++v)
      for (int u = 40; u < 120; ++u) {
        const float z = f.depth_m[static_cast<std::size_t>(v * 160 + u)];
        ASSERT_GT(z, 0.0f);
        const double truth = tilted_plane_depth(in, z0, alpha, u, v);
        const Eigen::Vector3d d((u - in.cx) / in.fx, (v - in.cy) / in.fy, 1.0);
        const double theta = std::acos(std::abs(n.dot(d.normalized())));
        const double e = z - truth;
        sum2_normalised += e * e / std::pow(kinect_axial_sigma_m(truth, theta), 2);
        sum2 += e * e;
        ++count;
      }
    EXPECT_NEAR(std::sqrt(sum2_normalised / count), 1.0, 0.06) << "alpha " << alpha_deg;
    spread.push_back(std::sqrt(sum2 / count));
  }
  EXPECT_GT(spread[1], 1.3 * spread[0]);
}

// The bucket table gives the offset of the thresholds' definition for every 16-bit
// uniform, and the offsets are the rounded Gaussian's: P(offset = i) = Phi((i + 1/2) /
// sigma) - Phi((i - 1/2) / sigma), the tails clipped into +-kMax.
TEST(RoundedGaussianOffset, TableMatchesTheThresholdsAndTheGaussian) {
  for (const double sigma : {0.0, 0.2, 0.8, 1.6, 4.0}) {
    const RoundedGaussianOffset offset(sigma);
    std::map<int, int> count;
    for (std::uint32_t u = 0; u < 65536; ++u) {
      ASSERT_EQ(offset(u), offset.by_thresholds(u)) << "sigma " << sigma << ", u " << u;
      ++count[offset(u)];
      if (u - offset.zero_from() < offset.zero_width()) {
        ASSERT_EQ(offset(u), 0) << u;
      }
    }
    const auto phi = [&](double x) {
      return sigma > 0 ? 0.5 * std::erfc(-x / (sigma * std::numbers::sqrt2)) : (x > 0 ? 1.0 : 0.0);
    };
    const int k = RoundedGaussianOffset::kMax;
    for (int i = -k; i <= k; ++i) {
      const double p = (i == k ? 1.0 : phi(i + 0.5)) - (i == -k ? 0.0 : phi(i - 0.5));
      EXPECT_NEAR(count[i] / 65536.0, p, 2.0 / 65536.0) << "sigma " << sigma << ", offset " << i;
    }
  }
}

TEST(RgbdRenderer, LateralNoiseMakesEdgesWander) {
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 2.0)));
  // Board edge a quarter pixel left of a column centre at 640x480 (1 px = 1/525 m at 1 m).
  const float edge_x = static_cast<float>(-0.25 / 525.0);
  scene.add_static(make_quad(edge_x, -2, 2, 2, {100, 100, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.0)));
  scene.commit();
  // First column of the board per row, in depth and in colour (the board is blue).
  struct Edges {
    std::set<int> depth, colour;
  };
  auto edges = [&](double lateral_px) {
    RgbdRendererParams p = params(640, 480, true, false);
    p.kinect.lateral_sigma_640_px = lateral_px;
    p.kinect.discontinuity_fraction = 10.0;
    RgbdRenderer r(p);
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 0, f);
    Edges e;
    for (int v = 100; v < 380; ++v) {
      for (int u = 300; u < 340; ++u) {
        const float z = f.depth_m[static_cast<std::size_t>(v * 640 + u)];
        if (z > 0 && z < 1.5) {
          e.depth.insert(u);
          break;
        }
      }
      for (int u = 300; u < 340; ++u) {
        const std::uint8_t* c = &f.rgb[3 * static_cast<std::size_t>(v * 640 + u)];
        if (c[2] > c[0] + 30) {
          e.colour.insert(u);
          break;
        }
      }
    }
    return e;
  };
  const Edges clean = edges(0.0), noisy = edges(0.8);
  EXPECT_EQ(clean.depth.size(), 1u);      // a straight edge
  EXPECT_GE(noisy.depth.size(), 2u);      // the depth edge wanders by a pixel or so
  EXPECT_EQ(noisy.colour, clean.colour);  // the colour image is not jittered
  EXPECT_EQ(clean.colour, clean.depth);   // registered: colour and depth edges coincide
}

TEST(RgbdRenderer, OutOfRangeGivesNoDepthButColour) {
  for (double z : {0.3, 5.0}) {
    Scene scene = plane_scene(z, {10, 200, 30});
    RgbdRenderer r(params(160, 120, true, true));
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 0, f);
    EXPECT_EQ(std::count(f.depth_m.begin(), f.depth_m.end(), 0.0f), 160 * 120) << "z = " << z;
    // The colour camera still sees the green wall.
    EXPECT_GT(f.rgb[3 * 6000 + 1], f.rgb[3 * 6000 + 0]);
  }
}

TEST(RgbdRenderer, GrazingSurfaceGivesNoDepth) {
  // A plane through the optical axis at 2 m, tilted by alpha about the image x axis:
  // the incidence angle at the centre is alpha.
  for (double alpha_deg : {60.0, 85.0}) {
    const double alpha = alpha_deg * std::numbers::pi / 180.0;
    Scene scene;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(0, 0, 2.0));
    T.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
    scene.add_static(make_quad(-0.5, -0.3, 0.5, 0.3, {200, 200, 200}), T);
    scene.commit();
    RgbdRenderer r(params(160, 120, false, false));
    RgbdFrame f;
    r.render(scene, kCameraAtOrigin, 0, 0, f);
    const float centre = f.depth_m[60 * 160 + 80];
    if (alpha_deg < 80.0)
      EXPECT_NEAR(centre, 2.0, 0.02);
    else
      EXPECT_EQ(centre, 0.0f);
  }
}

// A board at 1.2 m in front of a wall at 2.5 m covers x >= 0 (the image's right
// half). The projector sits at +x, right of the camera, so it cannot light a strip of
// the wall just left of the board's edge: the shadow lies on the far side of the edge
// from the projector, with a width fixed by the geometry.
TEST(RgbdRenderer, ProjectorShadowOnTheFarSideOfAnEdge) {
  const double z_board = 1.2, z_wall = 2.5;
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, z_wall)));
  scene.add_static(make_quad(0, -2, 2, 2, {100, 100, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, z_board)));
  scene.commit();
  RgbdRendererParams p = params(640, 480, false, true);
  p.kinect.discontinuity_fraction = 10.0;  // isolate the shadow from the edge rule
  RgbdRenderer r(p);
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  const auto& in = r.intrinsics();
  const int row = 240;
  const int edge_col = static_cast<int>(std::ceil(in.cx));  // first board column (x >= 0)
  // The projector ray from (b, 0, 0) to the wall point (xw, z_wall) crosses the board
  // plane at x = b + (xw - b) z_board / z_wall, which is on the board (>= 0) for
  // xw >= b (1 - z_wall / z_board): from there to the edge the wall is dark.
  const double b = p.kinect.projector_x_m;
  const double xw_min = b * (1 - z_wall / z_board);  // wall x where the shadow begins
  const int shadow_start = static_cast<int>(std::ceil(in.cx + in.fx * xw_min / z_wall));
  int shadowed = 0;
  for (int c = shadow_start + 1; c < edge_col - 1; ++c) {
    EXPECT_EQ(f.depth_m[row * 640 + c], 0.0f) << "column " << c;
    ++shadowed;
  }
  const int expected_width = static_cast<int>(in.fx * -xw_min / z_wall);
  EXPECT_GT(shadowed, expected_width - 4);
  // Outside the shadow: the wall on the left and the board on the right have depth.
  EXPECT_NEAR(f.depth_m[row * 640 + shadow_start - 3], z_wall, 0.02);
  EXPECT_NEAR(f.depth_m[row * 640 + edge_col + 2], z_board, 0.01);
  // The right edge of the board (x = 2 m) is off-image; nothing to the right is shadowed.
  for (int c = edge_col + 1; c < 640; ++c) ASSERT_GT(f.depth_m[row * 640 + c], 0.0f) << "column " << c;
  // Mirror the projector to the other side: the shadow moves off this edge.
  p.kinect.projector_x_m = -b;
  RgbdRenderer mirrored(p);
  mirrored.render(scene, kCameraAtOrigin, 0, 0, f);
  for (int c = shadow_start + 1; c < edge_col - 1; ++c) EXPECT_GT(f.depth_m[row * 640 + c], 0.0f);
}

TEST(RgbdRenderer, DepthDiscontinuityRemovesBackgroundEdgePixels) {
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3.0)));
  scene.add_static(make_quad(-0.3, -0.3, 0.3, 0.3, {100, 100, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.5)));
  scene.commit();
  RgbdRenderer r(params(160, 120, false, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  // Row 60: the board spans x in [-0.3, 0.3] at 1.5 m -> columns cx +- fx * 0.2.
  const auto& in = r.intrinsics();
  const int left = static_cast<int>(std::ceil(in.cx - in.fx * 0.2));  // first board column
  EXPECT_NEAR(f.depth_m[60 * 160 + left], 1.5, 0.01);                 // foreground edge pixel kept
  EXPECT_EQ(f.depth_m[60 * 160 + left - 1], 0.0f);                    // background next to it removed
  EXPECT_NEAR(f.depth_m[60 * 160 + left - 2], 3.0, 0.02);             // one further: kept
}

TEST(RgbdRenderer, IdenticalSeedsGiveIdenticalFramesOnAnyThreadCount) {
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3.0)));
  scene.add_body(make_box({0.5f, 0.5f, 0.5f}, {200, 20, 20}),
                 Eigen::Isometry3d(Eigen::Translation3d(0.2, 0, 1.5)));
  scene.commit();
  RgbdFrame a, b, c, d;
  RgbdRenderer r1(params(160, 120, true, true, 42, 1));
  RgbdRenderer r2(params(160, 120, true, true, 42, 2));
  RgbdRenderer r3(params(160, 120, true, true, 43, 2));
  r1.render(scene, kCameraAtOrigin, 0, 9, a);
  r2.render(scene, kCameraAtOrigin, 0, 9, b);
  r3.render(scene, kCameraAtOrigin, 0, 9, c);
  r2.render(scene, kCameraAtOrigin, 0, 10, d);
  EXPECT_EQ(a.depth_m, b.depth_m);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_NE(a.depth_m, c.depth_m);  // another seed, other noise
  EXPECT_NE(b.depth_m, d.depth_m);  // another frame, other noise
}

TEST(RgbdRenderer, MovingABodyChangesTheFrame) {
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3.0)));
  const BodyId box = scene.add_body(make_box({0.4f, 0.4f, 0.4f}, {200, 20, 20}),
                                    Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.5)));
  scene.commit();
  RgbdRenderer r(params(160, 120, false, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  const std::size_t centre = 60 * 160 + 80;
  EXPECT_NEAR(f.depth_m[centre], 1.3, 0.01);                // front face of the box
  EXPECT_GT(f.rgb[3 * centre], 2 * f.rgb[3 * centre + 1]);  // red
  scene.set_body_pose(box, Eigen::Isometry3d(Eigen::Translation3d(1.0, 0, 1.5)));
  scene.commit();
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  EXPECT_NEAR(f.depth_m[centre], 3.0, 0.02);
  scene.set_body_pose(box, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.5)));
  scene.set_body_visible(box, false);
  scene.commit();
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  EXPECT_NEAR(f.depth_m[centre], 3.0, 0.02);
}

TEST(RgbdRenderer, CheckerboardMarkerIsPrintedWithItsSquareSize) {
  // Marker on a plane facing the camera at 0.8 m; the first inner corner on the axis.
  CheckerTexture tex;
  Scene scene;
  Eigen::Isometry3d T = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.8));
  T.rotate(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));  // face the camera (-z)
  scene.add_static(make_checkerboard_marker(tex), T);
  scene.commit();
  RgbdRenderer r(params(640, 480, false, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  const auto& in = r.intrinsics();
  const double px_per_square = in.fx * tex.square_m / 0.8;
  auto luma = [&](double u, double v) {
    const std::size_t i =
        static_cast<std::size_t>(std::lround(v)) * 640 + static_cast<std::size_t>(std::lround(u));
    return int(f.rgb[3 * i]);
  };
  // Marker x runs along image +x; marker y along image -y (rotated about x).
  const double u0 = in.cx + 0.5 * px_per_square, v0 = in.cy - 0.5 * px_per_square;  // centre of square (0, 0)
  const int c00 = luma(u0, v0), c10 = luma(u0 + px_per_square, v0),
            c11 = luma(u0 + px_per_square, v0 - px_per_square);
  EXPECT_GT(std::abs(c00 - c10), 100);  // neighbours differ
  EXPECT_LT(std::abs(c00 - c11), 20);   // diagonal alike
}

TEST(Scene, StaticGeometryAddedAfterACommitIsSeen) {
  Scene scene = plane_scene(3.0);
  RgbdRenderer r(params(160, 120, false, false));
  RgbdFrame f;
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  EXPECT_NEAR(f.depth_m[60 * 160 + 80], 3.0, 0.02);
  scene.add_static(make_quad(-1, -1, 1, 1, {10, 10, 10}), Eigen::Isometry3d(Eigen::Translation3d(0, 0, 2.0)));
  scene.commit();
  r.render(scene, kCameraAtOrigin, 0, 0, f);
  EXPECT_NEAR(f.depth_m[60 * 160 + 80], 2.0, 0.01);
}

TEST(Scene, BodiesOfOneGroupMoveHideAndMaskOnTheirOwn) {
  // Three boxes in one group in front of a wall at 3 m: left, centre, right.
  Scene scene;
  scene.add_static(make_quad(-20, -20, 20, 20, {200, 200, 200}),
                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3.0)));
  const BodyGroupId group = scene.add_group();
  auto at = [](double x, double z) { return Eigen::Isometry3d(Eigen::Translation3d(x, 0, z)); };
  const Mesh box = make_box({0.2f, 0.2f, 0.2f}, {200, 20, 20});
  const BodyId left = scene.add_body(box, at(-0.5, 1.5), group);
  const BodyId centre = scene.add_body(box, at(0.0, 1.5), group);
  const BodyId right = scene.add_body(box, at(0.5, 1.5), group);
  scene.commit();
  RgbdRenderer r(params(160, 120, false, false));
  RgbdFrame f;
  const auto& in = r.intrinsics();
  auto depth_at = [&](double x, double z) {  // depth of the pixel that sees world point (x, 0, z)
    const long u = std::lround(in.fx * x / z + in.cx), v = std::lround(in.cy);
    return f.depth_m[static_cast<std::size_t>(v * 160 + u)];
  };
  // Rendered depth at the left, centre and right box positions.
  auto expect_depths = [&](double zl, double zc, double zr, std::uint64_t frame) {
    r.render(scene, kCameraAtOrigin, 0, frame, f);
    EXPECT_NEAR(depth_at(-0.5, zl), zl, 0.03) << "frame " << frame;
    EXPECT_NEAR(depth_at(0.0, zc), zc, 0.03) << "frame " << frame;
    EXPECT_NEAR(depth_at(0.5, zr), zr, 0.03) << "frame " << frame;
  };
  expect_depths(1.4, 1.4, 1.4, 0);
  // Small steps (refit), then a jump of one box relative to the others (rebuild).
  for (int i = 1; i <= 10; ++i) {
    scene.set_body_pose(centre, at(0.0, 1.5 - 0.01 * i));
    scene.commit();
  }
  scene.set_body_pose(right, at(0.5, 2.0));
  scene.commit();
  expect_depths(1.4, 1.3, 1.9, 1);
  // Hiding one body and masking another out of the camera leave the third.
  scene.set_body_visible(left, false);
  scene.set_body_mask(right, kRayMaskAll & ~kRayMaskCamera);
  scene.commit();
  expect_depths(3.0, 1.3, 3.0, 2);
  scene.set_body_visible(left, true);
  scene.commit();
  expect_depths(1.4, 1.3, 3.0, 3);
  EXPECT_THROW(scene.add_body(box, at(0, 1), group + 1), std::out_of_range);
}

TEST(Scene, RejectsAMeshWhoseColoursDoNotMatchItsTriangles) {
  Scene scene;
  Mesh m = make_box({1, 1, 1}, {1, 2, 3});
  m.colors.pop_back();
  try {
    scene.add_body(m);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("12 triangles"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cocarry::sim
