cocarry_test(test_kinematics test_chain.cpp LIBS cocarry_core_kinematics LABELS unit)
