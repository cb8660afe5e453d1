aquaev_add_test(test_io_config SOURCES test_yaml_params.cpp DEPS aquaev::io)
