# Compliance (IK + responsibility-based torque limits), base following, carry controller.
cocarry_core_component(control arm_compliance.cpp base_follower.cpp carry_controller.cpp DEPS kinematics devices)
