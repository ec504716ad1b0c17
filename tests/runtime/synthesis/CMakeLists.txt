# tests/runtime/synthesis: synthesis_tests (ctest names prefixed "synthesis.")
if(TARGET realbrush_runtime)
  add_executable(synthesis_tests
    color_test.cpp svg_path_test.cpp script_test.cpp canvas_test.cpp
    synthetic_media.cpp synthesis_test.cpp)
  target_include_directories(synthesis_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(synthesis_tests PRIVATE realbrush::runtime opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
                        GTest::gtest_main)
  gtest_discover_tests(synthesis_tests TEST_PREFIX "synthesis." DISCOVERY_MODE PRE_TEST)
endif()
