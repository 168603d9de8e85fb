#pragma once
// The robot's kinematic description as core sees it: plain data, filled from the URDF
// by hw/ (hw/robot/urdf_loader.hpp). Frames (REP 103): x forward, y left, z up.
//
//   base_link   on the floor at the centre of the base
//   trunk_link  = T_base_trunk0 * lift(z = trunk_height_m)     (prismatic, metres)
//   torso_link  = trunk_link * yaw(torso_yaw_rad)               (revolute about z)
//   <side>_hand = torso_link * left_arm / right_arm chain (7 joints, shoulder to wrist)
//   camera      = torso_link * head chain (pan, tilt) -> optical frame (z forward)
//   base laser fixed on base_link, chest laser fixed on torso_link

#include <array>

#include "core/kinematics/chain.hpp"

namespace cocarry {

enum class Side { left = 0, right = 1 };

struct BaseGeometry {
  double length_m = 0.6;  // footprint along x
  double width_m = 0.45;  // footprint along y
  // Steering axes of the four drive pairs in base_link (front-left, front-right,
  // rear-left, rear-right), and the half distance between the two wheels of a pair.
  std::array<Eigen::Vector2d, 4> drive_positions_m{};
  double wheel_radius_m = 0.05;
  double pair_half_separation_m = 0.04;
  double max_speed_m_s = 0.6;
  double max_accel_m_s2 = 0.5;
  double max_yaw_rate_rad_s = 1.0;
  double max_yaw_accel_rad_s2 = 1.0;
};

struct RobotModel {
  Chain left_arm;   // torso_link -> left_hand (grasp frame between the fingertips)
  Chain right_arm;  // torso_link -> right_hand
  Chain head;       // torso_link -> camera_optical (joints: pan, tilt)

  Eigen::Isometry3d T_base_trunk0 = Eigen::Isometry3d::Identity();
  double trunk_min_m = 0.0, trunk_max_m = 0.9;
  double torso_yaw_min_rad = -1.5, torso_yaw_max_rad = 1.5;

  Eigen::Isometry3d T_base_base_laser = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_torso_chest_laser = Eigen::Isometry3d::Identity();

  BaseGeometry base;

  const Chain& arm(Side side) const { return side == Side::left ? left_arm : right_arm; }

  Eigen::Isometry3d T_base_torso(double trunk_height_m, double torso_yaw_rad) const {
    return T_base_trunk0 * Eigen::Translation3d(0, 0, trunk_height_m) *
           Eigen::AngleAxisd(torso_yaw_rad, Eigen::Vector3d::UnitZ());
  }
};

}  // namespace cocarry
