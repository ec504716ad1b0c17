# tests/runtime/geometry
if(TARGET realbrush_runtime)
  add_executable(test_runtime_geometry
    polyline_test.cpp mba_test.cpp vectorize_test.cpp uv_test.cpp exemplar_data_test.cpp interaction_test.cpp)
  target_include_directories(test_runtime_geometry PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/geometry)
  target_link_libraries(test_runtime_geometry PRIVATE realbrush::runtime GTest::gtest_main opencv_imgproc)
  gtest_discover_tests(test_runtime_geometry TEST_PREFIX "runtime.geometry." DISCOVERY_TIMEOUT 30)
endif()
