# cocarry_sim_world: add_library(cocarry_sim_world STATIC ...) and target_link_libraries(cocarry_sim INTERFACE cocarry_sim_world)
