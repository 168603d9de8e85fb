# cocarry_sim_sensors: the Embree ray-cast Kinect and laser scanners, their scene,
# simulated devices and the TUM RGB-D recorder. Needs only core's device types (and
# the header-only sim/world/ground_truth.hpp), so it builds independently of the rest.
add_library(cocarry_sim_sensors STATIC
  mesh.cpp
  scene.cpp
  worker_pool.cpp
  rgbd_renderer.cpp
  laser_renderer.cpp
  sim_devices.cpp
  tum_writer.cpp
  world_scene.cpp
  demo_world.cpp
)
target_include_directories(cocarry_sim_sensors PUBLIC ${COCARRY_SOURCE_DIR})
target_link_libraries(cocarry_sim_sensors
  PUBLIC cocarry_core_devices Eigen3::Eigen
  PRIVATE embree Threads::Threads ${OpenCV_LIBS})
target_include_directories(cocarry_sim_sensors SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cocarry_sim INTERFACE cocarry_sim_sensors)
# The renderer's per-pixel float loops vectorise only when the compiler may evaluate a
# compare or a sqrt without regard to FP exception flags and errno, which nothing here
# reads (the values are IEEE's either way).
set_source_files_properties(rgbd_renderer.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math;-fno-math-errno")
