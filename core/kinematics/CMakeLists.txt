cocarry_core_component(kinematics chain.cpp diff_ik.cpp)
