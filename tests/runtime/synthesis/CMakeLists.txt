# tests/runtime/synthesis: synthesis_tests (ctest names prefixed "synthesis.")
if(TARGET realbrush_runtime)
  add_executable(synthesis_tests
    color_test.cpp svg_path_test.cpp script_test.cpp canvas_test.cpp
    synthetic_media.cpp synthesis_test.cpp library_index_test.cpp grain_test.cpp stroke_shape.cpp)
  target_sources(synthesis_tests PRIVATE index_cache_test.cpp)  # issue 17: the index cache
  target_include_directories(synthesis_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(synthesis_tests PRIVATE realbrush::runtime realbrush::db opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
                        GTest::gtest_main)
  gtest_discover_tests(synthesis_tests TEST_PREFIX "synthesis." DISCOVERY_MODE PRE_TEST)
endif()

# Hold-one-out on the extracted sample media: needs the sample_extracted fixture.
if(TARGET realbrush_runtime)
  add_executable(synthesis_sample_tests hold_one_out_test.cpp)
  target_include_directories(synthesis_sample_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_compile_definitions(synthesis_sample_tests PRIVATE REALBRUSH_SAMPLES_DIR="${REALBRUSH_SAMPLES_DIR}")
  target_link_libraries(synthesis_sample_tests PRIVATE realbrush::runtime realbrush::db opencv_imgproc
                        opencv_imgcodecs nlohmann_json::nlohmann_json GTest::gtest_main)
  add_test(NAME synthesis.HoldOneOutOnSampleMedia COMMAND synthesis_sample_tests)
  add_executable(synthesis_look_tests stroke_look_test.cpp stroke_shape.cpp)
  target_compile_definitions(synthesis_look_tests PRIVATE REALBRUSH_SAMPLES_DIR="${REALBRUSH_SAMPLES_DIR}")
  target_link_libraries(synthesis_look_tests PRIVATE realbrush::runtime realbrush::db opencv_imgproc
                        opencv_imgcodecs nlohmann_json::nlohmann_json GTest::gtest_main)
  add_test(NAME synthesis.StrokeLookOnSampleMedia COMMAND synthesis_look_tests)
  # The same measures on any library and real pen paths (scripts/eval-look.sh; not a test).
  add_executable(rb-look-eval look_eval.cpp stroke_shape.cpp)
  target_link_libraries(rb-look-eval PRIVATE realbrush::runtime realbrush::db opencv_imgproc opencv_imgcodecs
                        nlohmann_json::nlohmann_json)
  set_tests_properties(synthesis.StrokeLookOnSampleMedia PROPERTIES FIXTURES_REQUIRED sample_extracted
                       ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR} TIMEOUT 600)
  set_tests_properties(synthesis.HoldOneOutOnSampleMedia PROPERTIES FIXTURES_REQUIRED sample_extracted
                       ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR} TIMEOUT 600)
endif()

if(TARGET rb-paint)
  add_test(NAME synthesis.cli.BadInputFailsCleanlyAndKeepsTheOutput
           COMMAND ${CMAKE_COMMAND} -DRB_PAINT=$<TARGET_FILE:rb-paint> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
endif()
if(TARGET rb-paint)
  # The demo picture from the extracted sample library (look at demo.png in this folder).
  add_test(NAME synthesis.cli.DemoScriptPaintsFromTheSampleLibrary
           COMMAND rb-paint ${PROJECT_SOURCE_DIR}/runtime/scripts/demo.json
                   --library ${REALBRUSH_SAMPLES_DIR}/extracted.rblib
                   -o ${CMAKE_CURRENT_BINARY_DIR}/demo.png --trace ${CMAKE_CURRENT_BINARY_DIR}/demo-trace.json)
  set_tests_properties(synthesis.cli.DemoScriptPaintsFromTheSampleLibrary PROPERTIES
                       FIXTURES_REQUIRED sample_extracted TIMEOUT 300)
endif()

# Full-colour exemplars (issue 14) on the glitter and two-tone sample media, made in the test.
if(TARGET realbrush_runtime AND TARGET realbrush_annotate AND TARGET realbrush_samples_load)
  add_executable(synthesis_colour_tests full_colour_test.cpp)
  target_link_libraries(synthesis_colour_tests PRIVATE realbrush::runtime realbrush::annotate realbrush::samples_load
                        realbrush::db opencv_imgproc opencv_imgcodecs GTest::gtest_main)
  gtest_discover_tests(synthesis_colour_tests TEST_PREFIX "synthesis." DISCOVERY_MODE PRE_TEST
                       PROPERTIES TIMEOUT 120)
endif()

# The quality pass (issue 14, §5.2) on a streaky synthetic medium.
if(TARGET realbrush_runtime)
  add_executable(synthesis_quality_tests quality_pass_test.cpp synthetic_media.cpp)
  target_include_directories(synthesis_quality_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(synthesis_quality_tests PRIVATE realbrush::runtime opencv_imgproc opencv_imgcodecs
                        nlohmann_json::nlohmann_json GTest::gtest_main)
  gtest_discover_tests(synthesis_quality_tests TEST_PREFIX "synthesis." DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 60)
endif()
# The quality pass on any library (real scans, sample media; not a test).
if(TARGET realbrush_runtime)
  add_executable(rb-quality-eval quality_eval.cpp)
  target_include_directories(rb-quality-eval PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(rb-quality-eval PRIVATE realbrush::runtime opencv_imgproc opencv_imgcodecs)
endif()
