# cocarry_sim_sensors: add_library(cocarry_sim_sensors STATIC ...) and target_link_libraries(cocarry_sim INTERFACE cocarry_sim_sensors)
