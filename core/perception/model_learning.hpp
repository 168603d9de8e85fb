#pragma once
// Model learning (section V.B.2): views of the object standing next to a checkerboard on
// the floor. Per view: the camera pose from the checkerboard (OpenCV
// findChessboardCorners + cornerSubPix + solvePnP), segmentation of the points whose
// projection onto the board plane lies inside a convex hull (given in the board frame)
// and whose height above the plane is within a range, fusion into one surfel map in the
// object frame, and SIFT features on the segmented object attached to their 3D points.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "core/perception/object_model.hpp"

namespace cocarry {

struct CheckerboardParams {
  int inner_corners_x = 5;  // along the board's x axis
  int inner_corners_y = 4;
  double square_m = 0.0365;
};

// Board frame: origin at the first inner corner OpenCV reports, x along the rows of
// corners, y along the columns, z = x cross y. Returns false when the board is not found.
bool detect_checkerboard(const RgbdFrame& frame, const CheckerboardParams& board,
                         Eigen::Isometry3d& T_camera_board);

struct ModelLearningParams {
  CheckerboardParams board;
  // Hull vertices in the board plane (board frame x, y) [m]; their convex hull is used.
  std::vector<Eigen::Vector2d> hull_board_m;
  // Height range above the board plane, measured toward the camera side [m]: min above 0
  // drops the floor.
  double min_height_m = 0.01;
  double max_height_m = 1.2;
  // The object frame in the board frame (origin and axes of the learned model); the
  // object frame's z must point away from the floor for pitch to mean what the lift
  // detector expects.
  Eigen::Isometry3d T_board_object = Eigen::Isometry3d::Identity();
  SurfelMapParams map = [] {
    SurfelMapParams p;
    p.lambda = 0.005;  // the authors' object training
    return p;
  }();
  int max_features_per_view = 1000;
};

struct LearnedView {
  bool board_found = false;
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
  int object_points = 0;
  int features = 0;
};

class ModelLearner {
 public:
  // Throws std::invalid_argument when the hull has fewer than 3 vertices or the height
  // range is empty.
  explicit ModelLearner(const ModelLearningParams& params);

  // One training view; skipped (board_found = false) when the board is not visible.
  LearnedView add_view(const RgbdFrame& frame);
  // Same with a camera pose known otherwise (e.g. tests, or a calibrated rig).
  LearnedView add_view(const RgbdFrame& frame, const Eigen::Isometry3d& T_camera_board);

  // Finalises and returns the model (the learner may continue to add views afterwards).
  const ObjectModel& finish();
  const ObjectModel& model() const { return model_; }

 private:
  bool inside_hull(const Eigen::Vector2d& p) const;

  ModelLearningParams params_;
  std::vector<Eigen::Vector2d> hull_;  // counter-clockwise
  ObjectModel model_;
  std::vector<std::uint8_t> mask_;
};

}  // namespace cocarry
