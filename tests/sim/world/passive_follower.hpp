#pragma once
// An "ideal passive partner" for world tests, using device data only (joint encoders and
// the robot model): the arms hold their grasp posture with the servos' own stiffness, the
// base drives so that the hands return to their initial pose relative to the base, and the
// trunk lifts once the table has pulled the hands forward (the human lifting tilts the
// table about the robot-side legs) and lowers once the hands are pulled down at the goal.

#include <cmath>

#include "core/devices/devices.hpp"
#include "core/kinematics/robot_model.hpp"

namespace cocarry::sim::testing {

struct PassiveFollowerParams {
  double gain_1_s = 50.0;  // base velocity per metre of hand displacement
  double yaw_gain_1_s = 40.0;
  double dead_range_m = 0.001;
  double lift_trigger_m = 0.006;  // displacement of the hands that means "the human lifts"
  double lift_m = 0.15;
  double period_s = 0.01;            // how often step() is called
  double lower_after_still_s = 2.0;  // lowers once it has stood still this long after carrying ...
  double unload_rise_m = 0.015;      // ... or once its hands rise this much (the weight left them)
};

class PassiveFollower {
 public:
  PassiveFollower(const RobotModel& model, const RobotDevices& devices, PassiveFollowerParams params = {})
      : model_(model), dev_(devices), params_(params) {}

  void step() {
    ArmJointState js[2];
    dev_.left_arm->read(js[0]);
    dev_.right_arm->read(js[1]);
    ScalarJointState trunk, torso;
    dev_.trunk_lift->read(trunk);
    dev_.torso_yaw->read(torso);
    Eigen::Vector3d hand[2];
    for (int s = 0; s < 2; ++s) {
      Eigen::VectorXd q(kArmDof);
      for (int i = 0; i < kArmDof; ++i) q[i] = js[s].position_rad[i];
      hand[s] = model_.T_base_torso(trunk.position, torso.position) *
                forward_kinematics(model_.arm(static_cast<Side>(s)), q).translation();
    }
    if (!initialised_) {
      for (int s = 0; s < 2; ++s) {
        ArmServoCommand cmd;
        for (int i = 0; i < kArmDof; ++i) {
          cmd.goal_rad[i] = js[s].position_rad[i];
          cmd.torque_limit_nm[i] = model_.arm(static_cast<Side>(s)).joints[i].effort_limit;
        }
        (s == 0 ? dev_.left_arm : dev_.right_arm)->write(cmd);
        hand0_[s] = hand[s];
      }
      trunk0_ = trunk.position;
      initialised_ = true;
    }
    // Hands relative to where they were at the grasp, compensated for the trunk's own travel.
    const double trunk_shift = trunk.position - trunk0_;
    const Eigen::Vector3d mid = 0.5 * (hand[0] + hand[1]) - Eigen::Vector3d(0, 0, trunk_shift);
    const Eigen::Vector3d mid0 = 0.5 * (hand0_[0] + hand0_[1]);
    const Eigen::Vector3d d = mid - mid0;
    displacement_ = d;
    const Eigen::Vector3d line = hand[0] - hand[1], line0 = hand0_[0] - hand0_[1];
    const double dyaw =
        std::atan2(line0.x() * line.y() - line0.y() * line.x(), line0.head<2>().dot(line.head<2>()));

    if (phase_ == 0 && d.norm() > params_.lift_trigger_m) {
      dev_.trunk_lift->write(trunk0_ + params_.lift_m);
      phase_ = 1;
    } else if (phase_ == 1 && trunk_shift >= params_.lift_m - 1e-3) {
      // Carrying. Re-zero on the lifted posture: the table's weight bends the arms, which
      // is not a pull to follow.
      hand0_[0] = hand[0] - Eigen::Vector3d(0, 0, trunk_shift);
      hand0_[1] = hand[1] - Eigen::Vector3d(0, 0, trunk_shift);
      phase_ = 2;
    } else if (phase_ == 2 && travelled_m_ > 1.0 &&
               (still_s_ > params_.lower_after_still_s || d.z() > params_.unload_rise_m)) {
      // The human has stopped at the goal or put their end down: put the table down.
      dev_.trunk_lift->write(trunk0_);
      phase_ = 3;
    }
    BaseTwist cmd;
    if (phase_ == 2) {
      auto dead = [&](double v) {
        return std::abs(v) < params_.dead_range_m ? 0.0 : v - std::copysign(params_.dead_range_m, v);
      };
      cmd.vx_m_s = params_.gain_1_s * dead(d.x());
      cmd.vy_m_s = params_.gain_1_s * dead(d.y());
      cmd.wz_rad_s = params_.yaw_gain_1_s * dyaw;
    }
    dev_.base->write(cmd);
    Odometry odo;
    dev_.base->read(odo);
    const double speed = std::hypot(odo.twist.vx_m_s, odo.twist.vy_m_s);
    travelled_m_ += speed * params_.period_s;
    still_s_ = speed < 0.01 && std::abs(odo.twist.wz_rad_s) < 0.01 ? still_s_ + params_.period_s : 0.0;
  }

  int phase() const { return phase_; }
  const Eigen::Vector3d& displacement() const { return displacement_; }

 private:
  const RobotModel& model_;
  RobotDevices dev_;
  PassiveFollowerParams params_;
  bool initialised_ = false;
  Eigen::Vector3d hand0_[2];
  double trunk0_ = 0;
  Eigen::Vector3d displacement_ = Eigen::Vector3d::Zero();
  double travelled_m_ = 0, still_s_ = 0;
  int phase_ = 0;  // 0 wait for lift, 1 lifting, 2 carrying, 3 lowering
};

}  // namespace cocarry::sim::testing
