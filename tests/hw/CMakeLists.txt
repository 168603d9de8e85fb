# tests for hw/
cocarry_test(test_hw_urdf_loader test_urdf_loader.cpp LIBS cocarry_hw LABELS hw)
