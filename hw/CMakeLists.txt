# cocarry_hw: robot description (URDF), calibration, real-device drivers. Depends on core.
add_library(cocarry_hw STATIC)
target_link_libraries(cocarry_hw PUBLIC cocarry_core PRIVATE urdfdom::urdfdom_model)
add_subdirectory(robot)
