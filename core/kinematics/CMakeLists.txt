cocarry_core_component(kinematics chain.cpp)
