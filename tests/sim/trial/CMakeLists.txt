cocarry_test(test_trial_result test_trial_result.cpp LIBS cocarry_sim_trial LABELS unit)
cocarry_test(test_run_trial test_run_trial.cpp LIBS cocarry_sim_runner LABELS slow)
# Recovery paths staged in the world, whole trials (minutes of sim each).
cocarry_test(test_recovery test_recovery.cpp LIBS cocarry_sim_runner LABELS slow)
cocarry_test(test_table_model test_table_model.cpp LIBS cocarry_sim_runner LABELS unit)
# Two whole trials pinned to their result JSON (a refactoring must not change them).
cocarry_test(test_pinned_trials test_pinned_trials.cpp LIBS cocarry_sim_runner LABELS slow)
# Experiments over populations: seeds, generated rooms and tables, the reference runs.
cocarry_test(test_experiment test_experiment.cpp LIBS cocarry_sim_runner LABELS slow)
