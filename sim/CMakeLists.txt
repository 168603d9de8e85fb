# cocarry_sim: the simulated world, its physics, the human guide, the Embree sensors
# and the simulated devices. Depends on core and hw. Components as in core/.
add_library(cocarry_sim INTERFACE)
target_link_libraries(cocarry_sim INTERFACE cocarry_hw cocarry_core)
add_subdirectory(world)
add_subdirectory(sensors)
add_subdirectory(trial)
