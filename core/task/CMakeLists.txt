cocarry_core_component(task carry_state_machine.cpp)
cocarry_core_component(carry_robot carry_robot.cpp DEPS task control perception people kinematics)
