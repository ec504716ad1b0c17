# tests/capture: capture_tests (ctest names prefixed "capture.").
if(NOT TARGET realbrush_capture)
  return()
endif()
find_package(TIFF REQUIRED)
add_executable(capture_tests
  test_import.cpp
  test_camera.cpp
  test_calibration.cpp
  test_split.cpp
  sanitizer_options.cpp
)
target_link_libraries(capture_tests PRIVATE realbrush::capture GTest::gtest_main TIFF::TIFF
                      opencv_imgcodecs opencv_aruco nlohmann_json::nlohmann_json)
target_include_directories(capture_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Crops of the real MIT/CC0 sheets and textures with hand-marked strokes (tests/data/real/README.md).
target_compile_definitions(capture_tests PRIVATE REALBRUSH_SPLIT_FIXTURES="${PROJECT_SOURCE_DIR}/tests/data/real")
gtest_discover_tests(capture_tests TEST_PREFIX "capture." DISCOVERY_TIMEOUT 60)
# The split scored on whole sheets (scripts/eval-split.sh, needs ../shared; not a ctest).
add_executable(split_eval split_eval.cpp)
target_link_libraries(split_eval PRIVATE realbrush::capture opencv_imgcodecs nlohmann_json::nlohmann_json)
if(TARGET rb-capture)
  add_test(NAME capture.cli.EndToEnd COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke.sh $<TARGET_FILE:rb-capture>)
  set_tests_properties(capture.cli.EndToEnd PROPERTIES TIMEOUT 300)
endif()

# On the generated sample media (needs the sample_photos fixture from tests/samples).
if(TARGET realbrush_samples)
  add_executable(capture_samples_tests test_samples.cpp)
  target_link_libraries(capture_samples_tests PRIVATE realbrush::capture realbrush::samples GTest::gtest_main
                        opencv_imgcodecs)
  target_include_directories(capture_samples_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME capture.samples.EveryShapesSheetSplitsIntoItsStrokes COMMAND capture_samples_tests)
  set_tests_properties(capture.samples.EveryShapesSheetSplitsIntoItsStrokes PROPERTIES
                       FIXTURES_REQUIRED sample_photos TIMEOUT 600
                       ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR})
endif()
