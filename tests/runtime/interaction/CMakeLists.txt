# tests/runtime/interaction: smearing and smudging (§6). ctest names prefixed "interaction."
if(TARGET realbrush_runtime)
  add_executable(interaction_tests interaction_test.cpp synthetic_interaction.cpp
                 ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
  target_include_directories(interaction_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/interaction
                             ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(interaction_tests PRIVATE realbrush::runtime opencv_imgproc GTest::gtest_main)
  gtest_discover_tests(interaction_tests TEST_PREFIX "interaction." DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 300)
endif()

# On the extracted sample media: needs the sample_extracted fixture.
if(TARGET realbrush_runtime)
  add_executable(interaction_sample_tests sample_interaction_test.cpp)
  target_include_directories(interaction_sample_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/interaction)
  target_compile_definitions(interaction_sample_tests PRIVATE REALBRUSH_SAMPLES_DIR="${REALBRUSH_SAMPLES_DIR}")
  target_link_libraries(interaction_sample_tests PRIVATE realbrush::runtime opencv_imgproc GTest::gtest_main)
  add_test(NAME interaction.OnSampleMedia COMMAND interaction_sample_tests)
  set_tests_properties(interaction.OnSampleMedia PROPERTIES FIXTURES_REQUIRED sample_extracted
                       ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR} TIMEOUT 600)
endif()
