#pragma once
// A self-contained carry scene as world ground truth: a room with obstacle disks, the
// table between the robot and a walking person who holds it, the robot's links with
// arms on the table. For sensor tests, the sensor benchmark and recording demos
// without running the world simulation. Motion: everything advances along +x at
// speed_m_s and the person's legs swing, so frames differ over time.

#include "sim/world/ground_truth.hpp"

namespace cocarry::sim {

struct DemoCarryParams {
  double speed_m_s = 0.3;
  double start_x_m = -2.0;      // table centre at t = 0
  double head_tilt_rad = 0.55;  // camera pitched down toward the table
  double camera_height_m = 1.35;
};

WorldGroundTruth make_demo_carry_world(double t_s, const DemoCarryParams& params = {});

// Optical-frame pose (x right, y down, z forward) of a camera at eye looking at target,
// world z up. Precondition: target - eye is not vertical.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

}  // namespace cocarry::sim
