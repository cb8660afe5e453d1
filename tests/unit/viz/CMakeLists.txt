aquaev_add_test(test_viz_plot SOURCES test_viz_plot.cpp DEPS aquaev::viz)
