aquaev_add_test(test_core_camera SOURCES test_camera.cpp DEPS aquaev::core ${OpenCV_LIBS})
