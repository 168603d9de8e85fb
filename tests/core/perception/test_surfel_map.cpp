#include "core/perception/surfel_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "tests/core/perception/synthetic_scene.hpp"

namespace cocarry {
namespace {

TEST(SurfelMap, StatisticsMatchBruteForce) {
  SurfelMapParams params;
  params.min_resolution_m = 0.01;
  params.num_levels = 5;
  params.covariance_floor_m2 = 0.0;
  SurfelMap map(params);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-0.3, 0.3), col(0.0, 1.0);
  std::uniform_int_distribution<int> lvl(0, 4);
  const Eigen::Vector3d sensor(0.1, -0.2, 2.0);  // above everything: direction -> +z
  struct P {
    Eigen::Vector3d p, c;
    int level;
  };
  std::vector<P> points;
  for (int i = 0; i < 5000; ++i) {
    // Offset far from the origin so that uncentred accumulation would lose precision.
    P pt{Eigen::Vector3d(pos(rng) + 100.0, pos(rng) - 50.0, 0.05 * pos(rng)),
         Eigen::Vector3d(col(rng), col(rng), col(rng)), lvl(rng)};
    map.add_point(pt.p, pt.c, sensor + Eigen::Vector3d(100, -50, 0), pt.level);
    points.push_back(pt);
  }
  map.finalize();
  int checked = 0;
  for (int level = 0; level < 5; ++level) {
    for (const int n : map.level_nodes(level)) {
      const SurfelNode& node = map.nodes()[n];
      const int s = node.surfels[4];
      ASSERT_GE(s, 0);
      // Brute force over the points inside this voxel inserted at this level or finer.
      double count = 0;
      Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
      std::vector<Eigen::Matrix<double, 6, 1>> xs;
      for (const P& pt : points) {
        if (pt.level > level) continue;
        if (map.key_of(level, pt.p) != node.key) continue;
        Eigen::Matrix<double, 6, 1> x;
        x << pt.p, pt.c;
        xs.push_back(x);
        sum += x;
        count += 1;
      }
      const Surfel& sf = map.surfels()[s];
      ASSERT_EQ(sf.count, count);
      if (count < 3) continue;
      const Eigen::Matrix<double, 6, 1> mean = sum / count;
      Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
      for (const auto& x : xs) cov += (x - mean) * (x - mean).transpose();
      cov /= count;
      EXPECT_NEAR((sf.mean_m - mean.head<3>()).norm(), 0.0, 1e-9);
      EXPECT_NEAR((sf.colour - mean.tail<3>()).norm(), 0.0, 1e-9);
      EXPECT_NEAR((sf.cov_m2 - cov.topLeftCorner<3, 3>()).norm(), 0.0, 1e-9);
      EXPECT_NEAR((sf.colour_cov - cov.bottomRightCorner<3, 3>()).norm(), 0.0, 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(SurfelMap, ResolutionPerDistance) {
  SurfelMap map;                                  // min 0.0125 m, lambda 0.01
  EXPECT_EQ(map.finest_level_for_depth(0.5), 0);  // 5 mm -> clamped to 1.25 cm
  EXPECT_EQ(map.finest_level_for_depth(1.0), 1);  // 2 cm -> 2.5 cm voxels
  EXPECT_EQ(map.finest_level_for_depth(2.0), 3);  // 8 cm -> 10 cm voxels
  EXPECT_EQ(map.finest_level_for_depth(3.0), 4);  // 18 cm -> 20 cm voxels
  for (double d = 0.3; d < 5.0; d += 0.01) {
    const int l = map.finest_level_for_depth(d);
    const double want = std::max(0.0125, 0.02 * d * d);
    if (l < map.num_levels() - 1) {
      EXPECT_GE(map.resolution_m(l), want - 1e-12) << d;
    }
    if (l > 0) {
      EXPECT_LT(map.resolution_m(l - 1), want) << d;
    }
  }
}

TEST(SurfelMap, FramePointsGoToTheirDepthLevel) {
  // A wall at 2 m: no node may exist below level 3.
  std::mt19937 rng(1);
  test::Box wall;
  wall.T_world_box = Eigen::Translation3d(2.05, 0, 1.0) * Eigen::Isometry3d::Identity();
  wall.half_extent_m = Eigen::Vector3d(0.05, 3, 3);
  RgbdFrame frame;
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.0}, {1, 0, 1.0});
  test::SceneRenderParams rp;
  rp.floor = false;
  test::render({wall}, T_world_camera, test::kinect_intrinsics(160, 120), rp, rng, frame);
  SurfelMap map;
  map.add_frame(frame, Eigen::Isometry3d::Identity());
  map.finalize();
  EXPECT_EQ(map.level_nodes(0).size(), 0u);
  EXPECT_EQ(map.level_nodes(1).size(), 0u);
  EXPECT_EQ(map.level_nodes(2).size(), 0u);
  EXPECT_GT(map.level_nodes(3).size(), 10u);
  EXPECT_EQ(map.num_points(), 160u * 120u);
}

TEST(SurfelMap, PlaneNormalPointsToSensor) {
  std::mt19937 rng(2);
  RgbdFrame frame;
  // Oblique view of the floor with Kinect noise.
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.3}, {1.5, 0.3, 0});
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  test::render({}, T_world_camera, test::kinect_intrinsics(320, 240), rp, rng, frame);
  SurfelMap map;
  map.add_frame(frame, T_world_camera);  // map in the world frame
  map.finalize();
  int n = 0;
  for (int level = 2; level < map.num_levels(); ++level) {
    for (const int node : map.level_nodes(level)) {
      for (const int s : map.nodes()[node].surfels) {
        if (s < 0 || !map.surfels()[s].valid || map.surfels()[s].count < 50) continue;
        const Surfel& sf = map.surfels()[s];
        EXPECT_GT(sf.normal.z(), 0.99) << sf.normal.transpose() << " level " << level;
        EXPECT_NEAR(sf.mean_m.z(), 0.0, 0.01);
        ++n;
      }
    }
  }
  EXPECT_GT(n, 50);
}

TEST(SurfelMap, CoversVisibleSurfacesAndClearReuses) {
  std::mt19937 rng(4);
  const auto boxes = test::make_table(Eigen::Isometry3d(Eigen::Translation3d(1.5, 0, 0)));
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.4}, {1.5, 0, 0.6});
  RgbdFrame frame;
  test::render(boxes, T_world_camera, test::kinect_intrinsics(160, 120), {}, rng, frame);
  SurfelMap map;
  for (int rep = 0; rep < 2; ++rep) {
    map.clear();
    map.add_frame(frame, Eigen::Isometry3d::Identity());
    map.finalize();
    // Nearly every measured point (all but voxel fringes with < min_points) lies in a node
    // (10 cm or its own coarser finest level) holding
    // a valid surfel whose mean is within the voxel's reach of the point.
    const auto& K = frame.intrinsics;
    int total = 0, covered = 0;
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const float z = frame.depth_m[v * K.width + u];
        if (z <= 0) continue;
        ++total;
        const Eigen::Vector3d p((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
        const int level = std::max(3, map.finest_level_for_depth(z));
        const int n = map.find_node(level, p);
        if (n < 0) continue;
        for (const int s : map.nodes()[n].surfels) {
          if (s >= 0 && map.surfels()[s].valid &&
              (map.surfels()[s].mean_m - p).norm() < 2 * map.resolution_m(level)) {
            ++covered;
            break;
          }
        }
      }
    }
    EXPECT_GT(total, 10000);
    EXPECT_GT(covered, 0.93 * total) << covered << " of " << total;
  }
  const std::string json = map.to_json(3, 3);
  EXPECT_NE(json.find("\"resolution_m\":0.1"), std::string::npos);
  EXPECT_NE(json.find("\"normal\""), std::string::npos);
}

// Pixels whose point lies inside the crop box, counted over the whole image.
TEST(SurfelMap, FrameStatisticsMatchItsPointsOneByOne) {
  // add_frame's row runs (open voxel runs, a view direction per row, points from the
  // row's ray line) must give the statistics of inserting each pixel's point alone. The
  // oblique, noisy view mixes view directions within rows and splits runs at voxel faces.
  std::mt19937 rng(7);
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.4}, {1.5, 0.9, 0.6});
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  RgbdFrame frame;
  test::render(test::make_table(Eigen::Isometry3d(Eigen::Translation3d(1.5, 0.6, 0))), T_world_camera,
               test::kinect_intrinsics(320, 240), rp, rng, frame);
  SurfelMapParams params;
  params.compute_normals = false;
  SurfelMap by_frame(params), by_point(params);
  by_frame.add_frame(frame, T_world_camera);
  const CameraIntrinsics& K = frame.intrinsics;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const int i = v * K.width + u;
      const double z = frame.depth_m[i];
      if (!(z >= params.min_depth_m && z <= params.max_depth_m)) continue;
      const Eigen::Vector3d p =
          T_world_camera * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
      by_point.add_point(p, rgb_to_lab(frame.rgb[3 * i], frame.rgb[3 * i + 1], frame.rgb[3 * i + 2]),
                         T_world_camera.translation(), by_point.finest_level_for_depth(z));
    }
  by_frame.finalize();
  by_point.finalize();
  ASSERT_EQ(by_frame.num_points(), by_point.num_points());
  ASSERT_EQ(by_frame.surfels().size(), by_point.surfels().size());
  std::array<int, 6> directions{};
  for (const SurfelNode& node : by_frame.nodes()) {
    const int m = by_point.find_node(node.level, node.key);
    ASSERT_GE(m, 0);
    for (int d = 0; d < 6; ++d) {
      const int s = node.surfels[d], t = by_point.nodes()[m].surfels[d];
      ASSERT_EQ(s < 0, t < 0);
      if (s < 0) continue;
      const Surfel &a = by_frame.surfels()[s], &b = by_point.surfels()[t];
      ASSERT_EQ(a.count, b.count);
      EXPECT_NEAR((a.mean_m - b.mean_m).norm(), 0.0, 1e-9);
      EXPECT_NEAR((a.colour - b.colour).norm(), 0.0, 1e-9);
      EXPECT_NEAR((a.cov_m2 - b.cov_m2).norm(), 0.0, 1e-9);
      EXPECT_NEAR((a.cross_cov - b.cross_cov).norm(), 0.0, 1e-9);
      // Summed per run from the mean ray: within a voxel's angle of the exact sum.
      EXPECT_GT(a.view_dir.dot(b.view_dir), std::cos(1e-3));
      ++directions[d];
    }
  }
  // The view mixes at least two directions (the scene is not a single-direction case).
  EXPECT_GE(std::count_if(directions.begin(), directions.end(), [](int n) { return n > 10; }), 2);
}

std::size_t points_in_box(const RgbdFrame& f, const SurfelMapParams& mp, const SurfelInsertOptions& o) {
  const auto& K = f.intrinsics;
  std::size_t n = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const float z = f.depth_m[v * K.width + u];
      if (!(z >= mp.min_depth_m && z <= mp.max_depth_m)) continue;
      const Eigen::Vector3d p_b =
          o.T_box_map * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
      if ((p_b.array() >= o.box_min_m.array()).all() && (p_b.array() <= o.box_max_m.array()).all()) ++n;
    }
  return n;
}

TEST(SurfelMap, CropKeepsThePointsInsideTheBox) {
  // The crop scans only the box's image rectangle and depth range: it must keep the same
  // points as testing every pixel, for a box in view and one reaching behind the camera.
  std::mt19937 rng(5);
  const Eigen::Isometry3d T_world_table =
      Eigen::Translation3d(1.5, 0.1, 0) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.4}, {1.5, 0, 0.6});
  RgbdFrame frame;
  test::render(test::make_table(T_world_table), T_world_camera, test::kinect_intrinsics(320, 240), {}, rng,
               frame);
  SurfelMap map;
  SurfelInsertOptions o;
  o.crop = true;
  o.T_box_map = (T_world_camera.inverse() * T_world_table).inverse();  // box = table frame
  o.box_min_m = Eigen::Vector3d(-0.4, -0.2, 0.3);
  o.box_max_m = Eigen::Vector3d(0.3, 0.35, 0.9);
  const std::size_t inside = points_in_box(frame, map.params(), o);
  map.add_frame(frame, Eigen::Isometry3d::Identity(), o);
  EXPECT_GT(inside, 2000u);
  EXPECT_NEAR(double(map.num_points()), double(inside), 2.0);  // boundary rounding only
  o.T_box_map = Eigen::Isometry3d::Identity();  // camera frame: from behind the camera to 1.8 m
  o.box_min_m = Eigen::Vector3d(-0.3, -1.0, -1.0);
  o.box_max_m = Eigen::Vector3d(0.5, 1.0, 1.8);
  map.clear();
  map.add_frame(frame, Eigen::Isometry3d::Identity(), o);
  EXPECT_GT(points_in_box(frame, map.params(), o), 2000u);
  EXPECT_NEAR(double(map.num_points()), double(points_in_box(frame, map.params(), o)), 2.0);
}

TEST(SurfelMap, PixelStrideKeepsTheSurfels) {
  // At 640x480 a 2.5-5 cm voxel spans 10-20 pixels: every second pixel leaves every
  // well-filled surfel in place, with nearly the same mean and normal.
  std::mt19937 rng(6);
  const auto boxes = test::make_table(Eigen::Isometry3d(Eigen::Translation3d(1.5, 0, 0)));
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.4}, {1.5, 0, 0.6});
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  RgbdFrame frame;
  test::render(boxes, T_world_camera, test::kinect_intrinsics(640, 480), rp, rng, frame);
  SurfelMap all, some;
  SurfelInsertOptions sub;
  sub.pixel_stride = 2;
  all.add_frame(frame, Eigen::Isometry3d::Identity());
  some.add_frame(frame, Eigen::Isometry3d::Identity(), sub);
  all.finalize(), some.finalize();
  EXPECT_LT(some.num_points(), all.num_points() / 3);
  int checked = 0;
  for (int level = 0; level < all.num_levels(); ++level)
    for (const int n : all.level_nodes(level))
      for (int d = 0; d < 6; ++d) {
        const int s = all.nodes()[n].surfels[d];
        if (s < 0 || all.surfels()[s].count < 300) continue;
        const int m = some.find_node(level, all.nodes()[n].key);
        ASSERT_GE(m, 0);
        const int t = some.nodes()[m].surfels[d];
        ASSERT_GE(t, 0);
        ASSERT_TRUE(some.surfels()[t].valid);
        EXPECT_LT((some.surfels()[t].mean_m - all.surfels()[s].mean_m).norm(), 0.1 * all.resolution_m(level));
        EXPECT_GT(std::abs(some.surfels()[t].normal.dot(all.surfels()[s].normal)), 0.9);
        ++checked;
      }
  EXPECT_GT(checked, 50);
}

}  // namespace
}  // namespace cocarry
