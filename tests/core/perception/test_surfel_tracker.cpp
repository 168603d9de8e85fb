#include "core/perception/surfel_tracker.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tests/core/perception/synthetic_scene.hpp"

namespace cocarry {
namespace {

double rot_err_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}
double trans_err_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  T.linear() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return T;
}

class SurfelTrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new SurfelMap(test::build_table_model(test::model_map_params())); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static SurfelMap* model_;

  // Robot's head camera 1.3 m in front of the table, looking down at it.
  const Eigen::Isometry3d T_world_camera_ = test::look_at({0, 0, 1.5}, {1.3, 0, 0.6});
  test::SceneRenderParams render_params_{1.425e-3, true, 5.0};
};
SurfelMap* SurfelTrackerTest::model_ = nullptr;

TEST_F(SurfelTrackerTest, ModelHasSurfelsOnAllLevels) {
  // Training views are 1.6-2.4 m away: 2 lambda d^2 >= 2.6 cm, so level 0 stays empty.
  for (int l = 1; l < model_->num_levels(); ++l) EXPECT_GT(model_->level_nodes(l).size(), 0u) << l;
  Eigen::Vector3d lo, hi;
  model_->bounds(lo, hi);
  EXPECT_NEAR(hi.z(), 0.75, 0.03);
  EXPECT_NEAR(hi.x() - lo.x(), 1.0, 0.06);
}

struct Offset {
  double x, y, z, roll_deg, pitch_deg, yaw_deg;
};

TEST_F(SurfelTrackerTest, RecoversKnownOffsets) {
  const std::vector<Offset> offsets = {{0.10, 0, 0, 0, 0, 0},         {0, 0.10, 0, 0, 0, 0},
                                       {0, 0, 0.10, 0, 0, 0},         {-0.07, 0.07, 0, 0, 0, 0},
                                       {0, 0, 0, 10, 0, 0},           {0, 0, 0, 0, 10, 0},
                                       {0, 0, 0, 0, 0, 10},           {0, 0, 0, 0, 0, -10},
                                       {0.05, -0.05, 0.03, 5, -5, 5}, {-0.06, 0.04, -0.04, -4, 4, -6}};
  std::mt19937 rng(7);
  const Eigen::Isometry3d T_world_table = pose(1.3, 0.05, 0, 0, 0, 0.1);
  RgbdFrame frame;
  test::render(test::make_table(T_world_table), T_world_camera_, test::kinect_intrinsics(160, 120),
               render_params_, rng, frame);
  const Eigen::Isometry3d T_camera_table = T_world_camera_.inverse() * T_world_table;
  SurfelTracker tracker(*model_);
  for (const Offset& o : offsets) {
    const double d = M_PI / 180;
    // Offset applied in the table frame.
    const Eigen::Isometry3d guess =
        T_camera_table * pose(o.x, o.y, o.z, o.roll_deg * d, o.pitch_deg * d, o.yaw_deg * d);
    const SurfelTrackResult r = tracker.track(frame, guess);
    EXPECT_FALSE(r.lost);
    EXPECT_LT(trans_err_m(r.T_camera_object, T_camera_table), 0.005)
        << o.x << " " << o.y << " " << o.z << " " << o.roll_deg << " " << o.pitch_deg << " " << o.yaw_deg;
    EXPECT_LT(rot_err_deg(r.T_camera_object, T_camera_table), 0.5)
        << o.x << " " << o.y << " " << o.z << " " << o.roll_deg << " " << o.pitch_deg << " " << o.yaw_deg;
    EXPECT_GT(r.matched_surfels, 50);
  }
}

// A carried table: moves away and turns while the human end is lifted (pitch), the
// robot's camera moves with odometry. Tracks frame to frame from the previous estimate
// plus the camera motion.
void run_sequence(const SurfelMap& model, const Eigen::Isometry3d& T_world_camera0,
                  const test::SceneRenderParams& rp, bool occluders, double& max_t, double& max_r,
                  double& rmse_t, double& rmse_r) {
  std::mt19937 rng(11);
  SurfelTracker tracker(model);
  max_t = 0, max_r = 0, rmse_t = 0, rmse_r = 0;
  Eigen::Isometry3d T_world_camera_prev = T_world_camera0;
  Eigen::Isometry3d estimate;
  RgbdFrame frame;
  for (int i = 0; i < 60; ++i) {
    const double s = i / 59.0;
    const Eigen::Isometry3d T_world_table =
        pose(1.3 + 0.4 * s, 0.1 * std::sin(3 * s), 0.1 * s, 0.0, -0.06 * s, 0.3 * std::sin(2 * s));
    const Eigen::Isometry3d T_world_camera =
        Eigen::Translation3d(0.35 * s, 0.1 * std::sin(3 * s), 0) *
        Eigen::AngleAxisd(0.2 * std::sin(2 * s), Eigen::Vector3d::UnitZ()) * T_world_camera0;
    auto boxes = test::make_table(T_world_table);
    if (occluders) {
      // The robot's hands at the near edge and the human's body at the far end.
      for (int side : {-1, 1}) {
        test::Box hand;
        hand.T_world_box = T_world_table * Eigen::Translation3d(-0.45, side * 0.2, 0.78);
        hand.half_extent_m = Eigen::Vector3d(0.06, 0.05, 0.05);
        hand.rgb[0] = 40, hand.rgb[1] = 40, hand.rgb[2] = 45;
        boxes.push_back(hand);
      }
      test::Box human;
      human.T_world_box = T_world_table * Eigen::Translation3d(0.75, 0.1, 0.9);
      human.half_extent_m = Eigen::Vector3d(0.15, 0.25, 0.9);
      human.rgb[0] = 40, human.rgb[1] = 60, human.rgb[2] = 150;
      boxes.push_back(human);
      test::Box arm;  // the human's forearm reaching over the table's far edge
      arm.T_world_box = T_world_table * Eigen::Translation3d(0.38, 0.1, 0.8);
      arm.half_extent_m = Eigen::Vector3d(0.15, 0.04, 0.04);
      arm.rgb[0] = 220, arm.rgb[1] = 170, arm.rgb[2] = 140;
      boxes.push_back(arm);
    }
    test::render(boxes, T_world_camera, test::kinect_intrinsics(160, 120), rp, rng, frame);
    const Eigen::Isometry3d T_camera_table = T_world_camera.inverse() * T_world_table;
    Eigen::Isometry3d guess;
    if (i == 0) {
      guess = T_camera_table * pose(0.03, -0.02, 0.01, 0.02, 0.02, 0.03);  // from global registration
    } else {
      guess = predict_object_pose(estimate, T_world_camera_prev.inverse() * T_world_camera);  // odometry
    }
    const SurfelTrackResult r = tracker.track(frame, guess);
    ASSERT_FALSE(r.lost) << "frame " << i;
    estimate = r.T_camera_object;
    T_world_camera_prev = T_world_camera;
    const double et = trans_err_m(estimate, T_camera_table), er = rot_err_deg(estimate, T_camera_table);
    max_t = std::max(max_t, et);
    max_r = std::max(max_r, er);
    rmse_t += et * et / 60;
    rmse_r += er * er / 60;
  }
  rmse_t = std::sqrt(rmse_t);
  rmse_r = std::sqrt(rmse_r);
  std::printf("sequence (occluders %d): RMSE %.4f m %.3f deg, max %.4f m %.3f deg\n", occluders, rmse_t,
              rmse_r, max_t, max_r);
}

TEST_F(SurfelTrackerTest, FollowsCarriedTable) {
  double max_t, max_r, rmse_t, rmse_r;
  run_sequence(*model_, T_world_camera_, render_params_, false, max_t, max_r, rmse_t, rmse_r);
  // Targets (5 mm, 0.5 deg) on the RMSE; single frames may exceed them a little.
  EXPECT_LT(rmse_t, 0.005);
  EXPECT_LT(rmse_r, 0.5);
  EXPECT_LT(max_t, 0.008);
  EXPECT_LT(max_r, 0.8);
}

TEST_F(SurfelTrackerTest, ToleratesHandsAndHumanOcclusion) {
  double max_t, max_r, rmse_t, rmse_r;
  run_sequence(*model_, T_world_camera_, render_params_, true, max_t, max_r, rmse_t, rmse_r);
  // Targets (5 mm, 0.5 deg) on the RMSE; single frames may exceed them a little.
  EXPECT_LT(rmse_t, 0.005);
  EXPECT_LT(rmse_r, 0.5);
  EXPECT_LT(max_t, 0.008);
  EXPECT_LT(max_r, 0.8);
}

TEST_F(SurfelTrackerTest, ReportsLostWhenTableIsGone) {
  std::mt19937 rng(5);
  RgbdFrame frame;
  test::render({}, T_world_camera_, test::kinect_intrinsics(160, 120), render_params_, rng, frame);
  SurfelTracker tracker(*model_);
  const SurfelTrackResult r = tracker.track(frame, T_world_camera_.inverse() * pose(1.3, 0, 0, 0, 0, 0));
  EXPECT_TRUE(r.lost);
}

TEST_F(SurfelTrackerTest, PixelStrideFollowsTheVoxelFootprint) {
  const Eigen::Isometry3d T_camera_table =
      T_world_camera_.inverse() * Eigen::Translation3d(1.3, 0, 0) * Eigen::Isometry3d::Identity();
  SurfelTrackerParams strided;
  strided.min_pixels_per_voxel_edge = 4;
  SurfelTracker tracker(*model_, strided);
  // 160x120: a finest voxel spans a few pixels, every pixel counts.
  EXPECT_EQ(tracker.scene_pixel_stride(test::kinect_intrinsics(160, 120), T_camera_table), 1);
  // 640x480: four times as many pixels per voxel edge.
  EXPECT_EQ(tracker.scene_pixel_stride(test::kinect_intrinsics(640, 480), T_camera_table), 2);
  // Farther away the finest voxels grow faster (d^2) than the pixel footprint (d).
  EXPECT_EQ(tracker.scene_pixel_stride(test::kinect_intrinsics(640, 480),
                                       Eigen::Translation3d(0, 0, 2.0) * T_camera_table),
            8);
  EXPECT_EQ(SurfelTracker(*model_)  // default: every pixel
                .scene_pixel_stride(test::kinect_intrinsics(640, 480), T_camera_table),
            1);
}

TEST(SurfelTrackerConfig, RejectsMismatchedResolution) {
  SurfelMap model;
  SurfelTrackerParams p;
  p.scene_map.min_resolution_m = 0.02;
  EXPECT_THROW(SurfelTracker(model, p), std::invalid_argument);
}

}  // namespace
}  // namespace cocarry
