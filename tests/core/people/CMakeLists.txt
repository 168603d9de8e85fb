# People tracking tests and bench_people (issue 9). The synthesiser and scenarios are
# test-only (they know the ground truth, so they never go into core).
add_library(cocarry_test_people_synth STATIC scan_synth.cpp scenarios.cpp people_score.cpp)
target_link_libraries(cocarry_test_people_synth PUBLIC cocarry_core_people)

cocarry_test(test_people test_segments.cpp test_tracker.cpp LIBS cocarry_test_people_synth LABELS unit)
# bench_people also runs on scans rendered from the simulated world (tests/sim/sensors).
cocarry_bench(bench_people bench_people.cpp LIBS cocarry_test_people_synth cocarry_test_people_world
  nlohmann_json::nlohmann_json)
# Own binary: it replaces the global operator new to count allocations.
cocarry_test(test_people_allocation test_allocation.cpp LIBS cocarry_test_people_synth LABELS unit)
