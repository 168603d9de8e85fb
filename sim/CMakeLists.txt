# cocarry_sim: the simulated world, its physics, the human guide, the Embree sensors
# and the simulated devices. Depends on core and hw.
add_library(cocarry_sim STATIC)
target_link_libraries(cocarry_sim PUBLIC cocarry_hw cocarry_core PRIVATE embree ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(cocarry_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_sources(cocarry_sim PRIVATE world/sim_clock.hpp)
set_target_properties(cocarry_sim PROPERTIES LINKER_LANGUAGE CXX)
