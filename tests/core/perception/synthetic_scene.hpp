#pragma once
// Test-only analytic RGB-D renderer: a textured table (top box + four leg boxes) on a
// checkered floor plane, optional occluding boxes, Gaussian depth noise. Exact ray
// casting, so tests know the true geometry. Not part of core (core sees only frames).

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"

namespace cocarry::test {

enum class Texture { table_top, leg, floor, occluder, checkerboard };

struct Box {
  Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extent_m = Eigen::Vector3d::Constant(0.1);
  Texture texture = Texture::occluder;
  std::uint8_t rgb[3] = {200, 150, 120};
  // Texture::checkerboard only: inner corners and square edge.
  int board_nx = 0, board_ny = 0;
  double board_square_m = 0;
};

struct TableGeometry {
  double length_m = 1.0;  // along the object x axis
  double width_m = 0.6;   // along y
  double height_m = 0.75;
  double top_thickness_m = 0.03;
  double leg_size_m = 0.05;
  double leg_inset_m = 0.04;
};

// Object frame of the table: origin on the floor below the top's centre, z up, x along
// the length.
std::vector<Box> make_table(const Eigen::Isometry3d& T_world_table, const TableGeometry& g = {});

struct SceneRenderParams {
  double depth_noise_coeff = 0.0;  // sigma_z = coeff * z^2 [1/m], Kinect ~1.425e-3
  bool floor = true;
  double max_range_m = 5.0;
};

// Camera: optical frame (x right, y down, z forward).
CameraIntrinsics kinect_intrinsics(int width, int height);

// Pose of an optical camera at position eye looking at target with world z up.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

void render(const std::vector<Box>& boxes, const Eigen::Isometry3d& T_world_camera, const CameraIntrinsics& K,
            const SceneRenderParams& params, std::mt19937& rng, RgbdFrame& frame);

}  // namespace cocarry::test

#include "core/perception/surfel_map.hpp"

namespace cocarry::test {

// A flat checkerboard lying on the floor: inner corners nx x ny, square edge s, white
// margin. Box frame: centre of the board, z up; the inner corner grid is centred too.
Box make_checkerboard(const Eigen::Isometry3d& T_world_board_centre, int nx = 5, int ny = 4,
                      double square_m = 0.0365);

// A table model fused from n_views rendered views around a table alone (what the
// checkerboard segmentation yields), with the true view poses. Model frame = table frame.
// points_out (optional) receives every 4th fused point in the table frame (a model
// cloud for point-based baselines).
SurfelMap build_table_model(const SurfelMapParams& params, int n_views = 8, int width = 640, int height = 480,
                            const TableGeometry& geometry = {},
                            std::vector<Eigen::Vector3f>* points_out = nullptr);

}  // namespace cocarry::test

#include "core/perception/object_model.hpp"

namespace cocarry::test {

// An object model (surfels + SIFT features) learned by core's ModelLearner from 12 views
// all around the table with their known camera poses (the checkerboard beside the table
// is hidden from the far side), hull and height segmentation as for the checkerboard.
ObjectModel learn_table_all_around();

// Model-map parameters used by the tests and the benchmark (lambda 0.005 as the authors'
// object training).
SurfelMapParams model_map_params();

}  // namespace cocarry::test
