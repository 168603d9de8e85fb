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
  // Refine the board's plane with the depth image (see detect_checkerboard).
  bool refine_with_depth = true;
};

// Board frame: x along the rows of inner_corners_x corners, y along the columns, z
// toward the camera (out of the printed side), origin at the inner corner whose
// diagonal neighbour outside the grid is a dark corner square (with 5 x 4 inner corners
// the two corner squares of a grid diagonal differ in colour, which fixes the frame
// whichever corner OpenCV starts at). Returns false when the board is not found or the
// corner squares that fix the frame are outside the image. The pose is solvePnP's on the
// sub-pixel corners; with refine_with_depth, its plane is replaced by the plane fitted to
// the frame's depth on the board and the grid fitted to the corners' rays cut with it.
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
  int object_points = 0;  // segmented pixels (fused into the map, except by add_features)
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
  // Only the SIFT features of the segmented object, no points fused: e.g. the same view
  // at a lower resolution, whose board is too small to detect, with the camera pose of
  // its full-resolution frame. SIFT's scale space starts at the image's resolution, so
  // a model for matching 160x120 frames needs features from 160x120 views.
  LearnedView add_features(const RgbdFrame& frame, const Eigen::Isometry3d& T_camera_board);

  // Finalises and returns the model (the learner may continue to add views afterwards).
  const ObjectModel& finish();
  const ObjectModel& model() const { return model_; }

 private:
  bool inside_hull(const Eigen::Vector2d& p) const;
  LearnedView add(const RgbdFrame& frame, const Eigen::Isometry3d& T_camera_board, bool fuse);

  ModelLearningParams params_;
  std::vector<Eigen::Vector2d> hull_;  // counter-clockwise
  ObjectModel model_;
  std::vector<std::uint8_t> mask_;
};

}  // namespace cocarry
