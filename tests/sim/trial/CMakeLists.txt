cocarry_test(test_trial_result test_trial_result.cpp LIBS cocarry_sim_trial LABELS unit)
cocarry_test(test_run_trial test_run_trial.cpp LIBS cocarry_sim_runner LABELS slow)
