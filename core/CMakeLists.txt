# cocarry_core: algorithms and data types; no I/O, no threads, no simulator code.
# May depend on Eigen, OpenCV and the standard library only.
add_library(cocarry_core STATIC)
target_include_directories(cocarry_core PUBLIC ${COCARRY_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(cocarry_core PUBLIC Eigen3::Eigen PRIVATE ${OpenCV_LIBS})
target_include_directories(cocarry_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Each area lists its own sources, so areas can grow independently.
add_subdirectory(geometry)
add_subdirectory(devices)
add_subdirectory(kinematics)
add_subdirectory(perception)
add_subdirectory(control)
add_subdirectory(people)
add_subdirectory(task)
