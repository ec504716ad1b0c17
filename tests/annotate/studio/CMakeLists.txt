# tests/annotate/studio: rb-annotate-studio driven through its widgets (Qt offscreen). ctest prefix "studio."
if(TARGET realbrush_studio)
  find_package(Qt6 6.2 COMPONENTS Test)
endif()
if(TARGET realbrush_studio AND Qt6Test_FOUND)
  add_library(studio_test_support STATIC studio_test_support.cpp studio_test_main.cpp)
  target_compile_definitions(studio_test_support PUBLIC REALBRUSH_STUDIO_SHOTS_DIR="${CMAKE_CURRENT_BINARY_DIR}/shots"
                             REALBRUSH_STUDIO_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  # realbrush_test_smudge (tests/annotate): the synthetic smudge pair with a known trail.
  target_link_libraries(studio_test_support PUBLIC realbrush::studio Qt6::Test GTest::gtest opencv_imgproc
                        realbrush_test_smudge)

  # A tiny library built in the test from a synthetic photo: needs no fixture.
  add_executable(studio_tests studio_synthetic_test.cpp studio_footprint_test.cpp studio_annotate_fixes_test.cpp
                 studio_views_test.cpp)
  target_link_libraries(studio_tests PRIVATE studio_test_support realbrush::capture opencv_imgcodecs)
  gtest_discover_tests(studio_tests TEST_PREFIX "studio." DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen TIMEOUT 300)

  # On a copy of the sample library (fixture sample_library).
  add_executable(studio_sample_tests studio_sample_test.cpp)
  target_link_libraries(studio_sample_tests PRIVATE studio_test_support)
  add_test(NAME studio.OnSampleLibrary COMMAND studio_sample_tests)
  set_tests_properties(studio.OnSampleLibrary PROPERTIES FIXTURES_REQUIRED sample_library TIMEOUT 600
                       ENVIRONMENT "QT_QPA_PLATFORM=offscreen;REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR}")

  add_test(NAME studio.HelpDescribesTheCommandLine COMMAND rb-annotate-studio --help)
  set_tests_properties(studio.HelpDescribesTheCommandLine PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen
                       PASS_REGULAR_EXPRESSION "\\[LIBRARY\\](.|\n)*Save marks(.|\n)*rb-annotate extract")
  add_test(NAME studio.MissingLibraryIsRefused COMMAND rb-annotate-studio /nonexistent/x.rblib)
  set_tests_properties(studio.MissingLibraryIsRefused PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen
                       PASS_REGULAR_EXPRESSION "/nonexistent/x.rblib: no such file")
endif()
