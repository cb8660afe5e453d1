aquaev_add_test(test_eval_trajectory SOURCES test_eval_trajectory.cpp DEPS aquaev::eval)
aquaev_add_test(test_eval_metrics SOURCES test_eval_metrics.cpp DEPS aquaev::eval aquaev::eval_plot)
