#cocarry_sim_trial : one carry trial(world + sensors + robot loop), its scoring and the
#Table I summary of an experiment.
add_library(cocarry_sim_trial STATIC trial_result.cpp trial_json.cpp)
    target_link_libraries(cocarry_sim_trial PUBLIC nlohmann_json::nlohmann_json)

        target_include_directories(cocarry_sim_trial PUBLIC ${COCARRY_SOURCE_DIR})
            target_link_libraries(cocarry_sim INTERFACE cocarry_sim_trial)
