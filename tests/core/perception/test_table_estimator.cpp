#include <gtest/gtest.h>

#include <random>

#include "core/perception/table_estimator.hpp"
#include "tests/core/perception/synthetic_scene.hpp"

namespace cocarry {
namespace {

// The table stands 1.3 m in front of the head camera; the base frame is the world frame.
class TableEstimatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new ObjectModel(test::learn_table_all_around()); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static ObjectModel* model_;

  void SetUp() override {
    T_world_table_.translation() = Eigen::Vector3d(1.3, 0.0, 0.0);
    std::mt19937 rng(3);
    test::render(test::make_table(T_world_table_), T_base_camera_, test::kinect_intrinsics(160, 120),
                 {1.425e-3, true, 5.0}, rng, frame_);
    frame_.stamp_s = 0.0;
  }

  // The model's frame is the table's (on the floor below the top's centre).
  Eigen::Isometry3d T_world_table_ = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T_base_camera_ = test::look_at({0, 0, 1.5}, {1.3, 0, 0.6});
  RgbdFrame frame_;
};
ObjectModel* TableEstimatorTest::model_ = nullptr;

TEST_F(TableEstimatorTest, AHeldTableSitsWhereTheHandsHoldItInTheCamerasOrientation) {
  Eigen::Isometry3d prior = T_world_table_;
  prior.translation() += Eigen::Vector3d(0.03, -0.02, 0.0);
  TableEstimator estimator(*model_, prior);
  estimator.remember_pose(0.0, Eigen::Isometry3d::Identity(), T_base_camera_);
  ASSERT_TRUE(estimator.update(frame_, TableMotion::standing));
  ASSERT_LT((estimator.estimate().T_base_table.translation() - T_world_table_.translation()).norm(), 0.02);

  // The hands say the grasp points are 5 cm further along the table than the camera
  // sees them (the error the tracker makes along a held table's length).
  GraspAnchor anchor;
  anchor.grasp_mid_table = Eigen::Vector3d(-0.45, 0.0, 0.735);
  anchor.hands_mid_base = T_world_table_ * anchor.grasp_mid_table + Eigen::Vector3d(0.05, 0.0, 0.0);
  // Standing tables ignore the hands.
  ASSERT_TRUE(estimator.update(frame_, TableMotion::standing, anchor));
  EXPECT_EQ(estimator.estimate().anchor_offset_m, 0.0);
  EXPECT_LT((estimator.estimate().T_base_table.translation() - T_world_table_.translation()).norm(), 0.02);

  ASSERT_TRUE(estimator.update(frame_, TableMotion::held, anchor));
  const TableEstimate& e = estimator.estimate();
  EXPECT_LT((e.T_base_table * anchor.grasp_mid_table - anchor.hands_mid_base).norm(), 1e-9);
  EXPECT_NEAR(e.anchor_offset_m, 0.05, 0.02) << "the tracker still saw the table where it is";
  // The orientation is the camera's: the table stands level.
  EXPECT_LT(Eigen::AngleAxisd(e.T_base_table.linear()).angle(), 0.03);
  EXPECT_LT((e.T_odom_table.translation() - e.T_base_table.translation()).norm(), 1e-12);
}

}  // namespace
}  // namespace cocarry
