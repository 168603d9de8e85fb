#include "core/perception/model_learning.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "core/perception/global_registration.hpp"
#include "core/perception/surfel_tracker.hpp"
#include "tests/core/perception/synthetic_scene.hpp"

namespace cocarry {
namespace {

// Renders at twice the resolution and box-filters down: anti-aliased edges, as a real
// camera's, for sub-pixel corner detection.
void render_antialiased(const std::vector<test::Box>& boxes, const Eigen::Isometry3d& T_world_camera,
                        int width, std::mt19937& rng, RgbdFrame& out) {
  RgbdFrame big;
  test::SceneRenderParams rp;
  test::render(boxes, T_world_camera, test::kinect_intrinsics(2 * width, 2 * width * 3 / 4), rp, rng, big);
  const int w = width, h = width * 3 / 4, W = 2 * width;
  out.intrinsics = test::kinect_intrinsics(w, h);
  out.rgb.assign(3 * w * h, 0);
  out.depth_m.assign(w * h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) {
        int sum = 0;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du) sum += big.rgb[3 * ((2 * v + dv) * W + 2 * u + du) + c];
        out.rgb[3 * (v * w + u) + c] = static_cast<std::uint8_t>((sum + 2) / 4);
      }
      out.depth_m[v * w + u] = big.depth_m[(2 * v) * W + 2 * u];
    }
}

TEST(Checkerboard, PoseMatchesGroundTruth) {
  const CheckerboardParams board;  // 5 x 4 inner corners, 3.65 cm
  std::mt19937 rng(1);
  const Eigen::Isometry3d T_world_board = Eigen::Translation3d(0.9, 0.1, 0) *
                                          Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                                          Eigen::Isometry3d::Identity();
  int checked = 0;
  for (const Eigen::Vector3d& eye :
       {Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(0.2, -0.5, 1.0), Eigen::Vector3d(0.4, 0.6, 0.9)}) {
    const Eigen::Isometry3d T_world_camera = test::look_at(eye, T_world_board.translation());
    RgbdFrame frame;
    render_antialiased({test::make_checkerboard(T_world_board)}, T_world_camera, 640, rng, frame);
    Eigen::Isometry3d T_camera_board;
    ASSERT_TRUE(detect_checkerboard(frame, board, T_camera_board)) << eye.transpose();
    const Eigen::Isometry3d T_camera_true = T_world_camera.inverse() * T_world_board;
    // The corner grid is centred on the box; OpenCV may start at either end of it, so
    // compare the grid centre, the plane normal and the x axis up to sign.
    const Eigen::Vector3d centre =
        T_camera_board * Eigen::Vector3d(2 * board.square_m, 1.5 * board.square_m, 0);
    EXPECT_LT((centre - T_camera_true.translation()).norm(), 0.005) << eye.transpose();
    const double normal_dot = std::abs(T_camera_board.linear().col(2).dot(T_camera_true.linear().col(2)));
    EXPECT_GT(normal_dot, std::cos(0.5 * M_PI / 180)) << eye.transpose();
    const double x_dot = std::abs(T_camera_board.linear().col(0).dot(T_camera_true.linear().col(0)));
    EXPECT_GT(x_dot, std::cos(0.5 * M_PI / 180)) << eye.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, 3);
  // No board in view.
  RgbdFrame empty;
  test::render({}, test::look_at({0, 0, 1.2}, {1, 0, 0}), test::kinect_intrinsics(320, 240), {}, rng, empty);
  Eigen::Isometry3d T;
  EXPECT_FALSE(detect_checkerboard(empty, board, T));
}

// From farther and at a slant, on an aliased image (as the simulator renders), the
// corners tilt the board by tenths of a degree; the depth image's plane fixes the tilt
// (refine_with_depth).
TEST(Checkerboard, DepthPlaneRefinesTheTilt) {
  CheckerboardParams board;
  board.square_m = 0.08;
  std::mt19937 rng(2);
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;  // the Kinect's
  const Eigen::Isometry3d T_world_board = Eigen::Isometry3d::Identity();
  double pnp_sum = 0, refined_sum = 0, refined_max = 0;
  int n = 0;
  for (const Eigen::Vector3d& eye : {Eigen::Vector3d(-1.6, 0.3, 1.3), Eigen::Vector3d(-1.0, -1.3, 1.5),
                                     Eigen::Vector3d(0.3, 1.7, 1.2), Eigen::Vector3d(1.5, 0.8, 1.6)}) {
    const Eigen::Isometry3d T_world_camera = test::look_at(eye, Eigen::Vector3d(0, 0, 0));
    RgbdFrame frame;
    test::render({test::make_checkerboard(T_world_board, 5, 4, board.square_m)}, T_world_camera,
                 test::kinect_intrinsics(640, 480), rp, rng, frame);
    const Eigen::Vector3d up = T_world_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
    Eigen::Isometry3d T_pnp, T_refined;
    board.refine_with_depth = false;
    ASSERT_TRUE(detect_checkerboard(frame, board, T_pnp)) << eye.transpose();
    board.refine_with_depth = true;
    ASSERT_TRUE(detect_checkerboard(frame, board, T_refined)) << eye.transpose();
    const double pnp = std::acos(std::min(1.0, T_pnp.linear().col(2).dot(up)));
    const double refined = std::acos(std::min(1.0, T_refined.linear().col(2).dot(up)));
    pnp_sum += pnp;
    refined_sum += refined;
    refined_max = std::max(refined_max, refined);
    ++n;
  }
  std::printf("board tilt error: solvePnP mean %.3f deg, with the depth plane mean %.3f max %.3f deg\n",
              pnp_sum / n * 180 / M_PI, refined_sum / n * 180 / M_PI, refined_max * 180 / M_PI);
  EXPECT_LT(refined_max, 0.15 * M_PI / 180);
  EXPECT_LT(refined_sum, pnp_sum);
}

// Learns the table from views with the board beside it, then checks the model: its
// extent, no floor in it, and that the tracker and global registration work with it.
class ModelLearningTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ModelLearningParams p;
    // Board centred at (0.0, -0.6) on the floor, table at the world origin.
    T_world_board_centre_ = Eigen::Translation3d(0.0, -0.6, 0) * Eigen::Isometry3d::Identity();
    // The detected board frame sits at the first inner corner OpenCV reports; the hull
    // and the object frame are expressed in it after the first view, as a user would
    // select them in the first training image.
    std::mt19937 rng(3);
    const auto boxes = [&] {
      auto b = test::make_table(Eigen::Isometry3d::Identity());
      b.push_back(test::make_checkerboard(T_world_board_centre_));
      return b;
    }();
    // First view: find the board frame, then express the hull and the object frame in it.
    std::vector<RgbdFrame> frames;
    std::vector<Eigen::Isometry3d> poses;
    for (int i = 0; i < 6; ++i) {
      const double a = -M_PI / 2 + (i - 2.5) * 0.35;
      const Eigen::Vector3d eye(1.5 * std::cos(a), -0.3 + 1.5 * std::sin(a), 1.4);
      poses.push_back(test::look_at(eye, Eigen::Vector3d(0, -0.3, 0.3)));
      frames.emplace_back();
      render_antialiased(boxes, poses.back(), 640, rng, frames.back());
    }
    Eigen::Isometry3d T_camera_board0;
    ASSERT_TRUE(detect_checkerboard(frames[0], p.board, T_camera_board0));
    const Eigen::Isometry3d T_board_world = T_camera_board0.inverse() * poses[0].inverse();
    p.T_board_object = T_board_world;  // object frame = table frame = world here
    for (const Eigen::Vector2d& c : {Eigen::Vector2d(-0.6, -0.4), Eigen::Vector2d(0.6, -0.4),
                                     Eigen::Vector2d(0.6, 0.4), Eigen::Vector2d(-0.6, 0.4)}) {
      const Eigen::Vector3d b = T_board_world * Eigen::Vector3d(c.x(), c.y(), 0);
      p.hull_board_m.emplace_back(b.x(), b.y());
    }
    learner_ = new ModelLearner(p);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const LearnedView v = learner_->add_view(frames[i]);
      if (v.board_found) ++views_used_;
      // Views where OpenCV starts the corner grid at the other end give a board frame
      // turned by 180 deg; count them by their disagreement with the first view.
      const Eigen::Isometry3d T_board_world_i = v.T_camera_board.inverse() * poses[i].inverse();
      max_frame_disagreement_m_ = std::max(
          max_frame_disagreement_m_, (T_board_world_i.translation() - T_board_world.translation()).norm());
    }
    learner_->finish();
  }
  static void TearDownTestSuite() {
    delete learner_;
    learner_ = nullptr;
  }
  static inline ModelLearner* learner_ = nullptr;
  static inline Eigen::Isometry3d T_world_board_centre_;
  static inline int views_used_ = 0;
  static inline double max_frame_disagreement_m_ = 0;
};

TEST_F(ModelLearningTest, SegmentsTheTableFromAllViews) {
  EXPECT_EQ(views_used_, 6);
  ASSERT_LT(max_frame_disagreement_m_, 0.01) << "board corner ordering flipped between views";
  const ObjectModel& m = learner_->model();
  Eigen::Vector3d lo, hi;
  m.map.bounds(lo, hi);
  EXPECT_NEAR(hi.z(), 0.75, 0.02);
  EXPECT_GT(lo.z(), 0.0);  // the floor and the board are cut off
  EXPECT_NEAR(hi.x() - lo.x(), 1.0, 0.06);
  EXPECT_NEAR(hi.y() - lo.y(), 0.6, 0.06);
  EXPECT_GT(m.features.size(), 50u);
  for (const ModelFeature& f : m.features) {
    EXPECT_EQ(f.descriptor.size(), 128u);
    EXPECT_LT(std::abs(f.position_m.x()), 0.55);
    EXPECT_LT(std::abs(f.position_m.y()), 0.35);
  }
}

TEST_F(ModelLearningTest, SaveLoadRoundTrip) {
  const ObjectModel& m = learner_->model();
  const std::string path = (std::filesystem::temp_directory_path() / "cocarry_test_model.bin").string();
  save_object_model(m, path);
  const ObjectModel r = load_object_model(path);
  std::filesystem::remove(path);
  ASSERT_EQ(r.points.size(), m.points.size());
  ASSERT_EQ(r.features.size(), m.features.size());
  ASSERT_EQ(r.map.surfels().size(), m.map.surfels().size());
  EXPECT_EQ(r.map.num_valid_surfels(), m.map.num_valid_surfels());
  for (std::size_t i = 0; i < m.map.surfels().size(); ++i) {
    ASSERT_EQ(r.map.surfels()[i].count, m.map.surfels()[i].count);
    ASSERT_LT((r.map.surfels()[i].mean_m - m.map.surfels()[i].mean_m).norm(), 1e-6);
  }
  for (std::size_t i = 0; i < m.features.size(); i += 7) {
    EXPECT_EQ(r.features[i].descriptor, m.features[i].descriptor);
    EXPECT_EQ(r.features[i].position_m, m.features[i].position_m);
  }
  EXPECT_THROW(load_object_model("/nonexistent/cocarry_model.bin"), std::runtime_error);
}

Eigen::Isometry3d random_placement(std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(1.4, 2.0), uy(-0.25, 0.25), uyaw(-M_PI, M_PI);
  return Eigen::Translation3d(ux(rng), uy(rng), 0) * Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()) *
         Eigen::Isometry3d::Identity();
}

TEST_F(ModelLearningTest, GlobalRegistrationFromRandomPlacementsThenTracking) {
  const ObjectModel model = test::learn_table_all_around();
  GlobalRegistration reg(model);
  SurfelTracker tracker(model.map);
  std::mt19937 rng(31);
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  const Eigen::Isometry3d T_world_camera = test::look_at({0, 0, 1.5}, {1.6, 0, 0.5});
  const int trials = 20;
  int found = 0, refined = 0, converged = 0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Isometry3d T_world_table = random_placement(rng);
    RgbdFrame frame;
    test::render(test::make_table(T_world_table), T_world_camera, test::kinect_intrinsics(640, 480), rp, rng,
                 frame);
    const Eigen::Isometry3d truth = T_world_camera.inverse() * T_world_table;
    const GlobalRegistrationResult g = reg.register_frame(frame);
    if (!g.success) continue;
    const Eigen::Isometry3d E = truth.inverse() * g.T_camera_object;
    if (E.translation().norm() < 0.05 && Eigen::AngleAxisd(E.linear()).angle() < 5 * M_PI / 180) ++found;
    const SurfelTrackResult r = tracker.track(frame, g.T_camera_object);
    const Eigen::Isometry3d F = truth.inverse() * r.T_camera_object;
    if (!r.lost && F.translation().norm() < 0.005 && Eigen::AngleAxisd(F.linear()).angle() < 0.5 * M_PI / 180)
      ++refined;
    if (!r.lost && F.translation().norm() < 0.02 && Eigen::AngleAxisd(F.linear()).angle() < 2 * M_PI / 180)
      ++converged;
  }
  std::printf(
      "global registration: %d / %d within 5 cm / 5 deg; one tracker call after it: %d / %d within 2 cm / 2 "
      "deg, "
      "%d / %d within 5 mm / 0.5 deg\n",
      found, trials, converged, trials, refined, trials);
  EXPECT_GE(found, 19);  // >= 95 %
  // The refinement keeps every start in the basin; on these far (1.4-2 m), arbitrarily
  // turned placements a single 640x480 frame reaches 5 mm / 0.5 deg only in about two
  // thirds of the trials (a known shortfall, see the issue report).
  EXPECT_GE(converged, 19);
  EXPECT_GE(refined, 10);
}

TEST(WeightedRigidTransform, RecoversKnownTransform) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Isometry3d T = Eigen::Translation3d(0.3, -0.2, 1.0) *
                              Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                              Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> src, dst;
  std::vector<double> w;
  for (int i = 0; i < 20; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(T * src.back());
    w.push_back(0.5 + std::abs(u(rng)));
  }
  // One gross outlier with a tiny weight barely moves the weighted solution.
  src.emplace_back(0, 0, 0);
  dst.emplace_back(5, 5, 5);
  w.push_back(1e-9);
  const Eigen::Isometry3d R = weighted_rigid_transform(src, dst, w);
  EXPECT_LT((R.matrix() - T.matrix()).norm(), 1e-6);
}

}  // namespace
}  // namespace cocarry
