#pragma once
// Controller input with both arms of the test robot in the carry posture, each target
// at its hand, the carry's compliance on both arms.

#include "core/control/carry_controller.hpp"
#include "tests/core/control/test_arm.hpp"

namespace cocarry::test {

inline CarryControlInput carry_posture_input(const RobotModel& model) {
  CarryControlInput in;
  const Vector7d ql = carry_posture(Side::left), qr = carry_posture(Side::right);
  for (int i = 0; i < kArmDof; ++i) {
    in.q_left_rad[i] = ql[i];
    in.q_right_rad[i] = qr[i];
  }
  in.T_torso_left_target = forward_kinematics(model.left_arm, ql);
  in.T_torso_right_target = forward_kinematics(model.right_arm, qr);
  in.left_compliance = in.right_compliance = kCarryCompliance;
  return in;
}

}  // namespace cocarry::test
