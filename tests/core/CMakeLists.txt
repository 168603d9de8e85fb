cocarry_test(test_kinematics kinematics/test_chain.cpp LIBS cocarry_core LABELS unit)
