#pragma once
// Test-only 2-D laser scan synthesiser for the people tests and bench_people: circles
// (legs, table legs, obstacle disks, robot parts), ellipses (trunks), line segments
// (walls, square posts), Gaussian range noise and dropouts, walking people with a
// leg-swing gait. Not part of core: it knows the ground truth.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "core/devices/devices.hpp"

namespace cocarry::people::synth {

enum class Label : std::uint8_t { none, leg, trunk, table_leg, obstacle, wall, robot_part, pillar };

struct Tag {
  Label label = Label::none;
  int owner = -1;  // person id for legs and trunks, object index otherwise
};

struct Circle {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.05;
  Tag tag;
};

struct Ellipse {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double semi_x_m = 0.12, semi_y_m = 0.2;  // along / across the ellipse's own x axis
  double yaw_rad = 0;
  Tag tag;
};

struct LineSegment {
  Eigen::Vector2d a_m = Eigen::Vector2d::Zero(), b_m = Eigen::Vector2d::Zero();
  Tag tag;
};

// What one laser plane cuts through, in the world frame.
struct Layer {
  std::vector<Circle> circles;
  std::vector<Ellipse> ellipses;
  std::vector<LineSegment> segments;
  void clear() {
    circles.clear();
    ellipses.clear();
    segments.clear();
  }
  void add_square(const Eigen::Vector2d& center_m, double side_m, double yaw_rad, Tag tag);
};

struct ScannerModel {
  double angle_min_rad = -135.0 * std::numbers::pi / 180.0;
  double angle_max_rad = 135.0 * std::numbers::pi / 180.0;
  double angle_increment_rad = 0.5 * std::numbers::pi / 180.0;  // SICK S300: 541 beams (as sim/sensors)
  double range_max_m = 30.0;
  double noise_sigma_m = 0.01;
  double dropout_probability = 0.002;
  int beams() const;
};

// Chest laser as sim/sensors simulates it (a Hokuyo UTM-30LX class scanner): 270 deg in
// 0.25 deg steps, 30 m.
inline ScannerModel chest_scanner() {
  ScannerModel m;
  m.angle_increment_rad = 0.25 * std::numbers::pi / 180.0;
  return m;
}

// Renders `layer` seen from T_world_laser into scan (resized to model.beams()); tags,
// if given, receive what each beam hit.
void render(const Layer& layer, const Eigen::Isometry2d& T_world_laser, const ScannerModel& model,
            double stamp_s, std::mt19937& rng, LaserScan& scan, std::vector<Tag>* tags = nullptr);

// A polyline path walked at constant speed after start_s (standing before and after).
struct Path {
  std::vector<Eigen::Vector2d> waypoints_m;
  double speed_m_s = 1.0;
  double start_s = 0;
  double length_m() const;
  // Position and heading at arc length s (clamped to the path).
  Eigen::Vector2d point_at(double s_m, double* heading_rad = nullptr) const;
  double arc_length_at(double t_s) const;
};

struct WalkingPerson {
  int id = 0;
  Path path;
  double leg_radius_m = 0.055;
  double hip_half_width_m = 0.1;
  double step_length_m = 0.6;
  double swing_fraction = 0.4;    // sagittal leg offset at 0.24 m height vs step length
  bool facing_backwards = false;  // walks backwards (e.g. leading the table while facing it)
  // Body centre and heading at time t.
  Eigen::Vector2d position_at(double t_s, double* heading_rad = nullptr) const;
  // Adds both legs (base layer) and trunk (chest layer) at time t.
  void add_to(double t_s, Layer* base, Layer* chest) const;
};

}  // namespace cocarry::people::synth
