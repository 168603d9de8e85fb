# cocarry_sim_trial: the trial result and Table I summary (light), and the trial runner
# that joins the world, the sensors and core's robot loop.
add_library(cocarry_sim_trial STATIC trial_result.cpp trial_json.cpp trial_csv.cpp trial_trace.cpp)
target_link_libraries(cocarry_sim_trial PUBLIC nlohmann_json::nlohmann_json)
target_include_directories(cocarry_sim_trial PUBLIC ${COCARRY_SOURCE_DIR})
target_link_libraries(cocarry_sim INTERFACE cocarry_sim_trial)

add_library(cocarry_sim_runner STATIC run_trial.cpp sim_rig.cpp table_model.cpp experiment.cpp)
target_link_libraries(cocarry_sim_runner PUBLIC cocarry_sim_trial cocarry_core_carry_robot cocarry_sim_world
  cocarry_sim_sensors cocarry_hw)
target_link_libraries(cocarry_sim INTERFACE cocarry_sim_runner)
