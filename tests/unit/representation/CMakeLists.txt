aquaev_add_test(test_representation_time_surface SOURCES test_representation_time_surface.cpp
                DEPS aquaev::representation)
aquaev_add_test(test_representation_metric SOURCES test_representation_metric.cpp
                DEPS aquaev::representation)
aquaev_add_test(test_representation_bayes_opt SOURCES test_representation_bayes_opt.cpp
                DEPS aquaev::representation)
aquaev_add_test(test_representation_tau_controller SOURCES test_representation_tau_controller.cpp
                DEPS aquaev::representation)
aquaev_add_test(test_representation_event_filter SOURCES test_representation_event_filter.cpp
                DEPS aquaev::representation)
