# tests/samples: the sample-media fixtures every other part uses, and the maker's own tests.
# Fixtures: sample_photos (the full set in REALBRUSH_SAMPLES_DIR), sample_library
# (REALBRUSH_SAMPLES_DIR/samples.rblib).
add_test(NAME samples.generate COMMAND rb-samples make --out ${REALBRUSH_SAMPLES_DIR})
set_tests_properties(samples.generate PROPERTIES FIXTURES_SETUP sample_photos TIMEOUT 900)

add_test(NAME samples.load
         COMMAND ${CMAKE_COMMAND} -DRB_SAMPLES=$<TARGET_FILE:rb-samples> -DDIR=${REALBRUSH_SAMPLES_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/load_samples.cmake)
set_tests_properties(samples.load PROPERTIES FIXTURES_REQUIRED sample_photos
                     FIXTURES_SETUP sample_library TIMEOUT 300)

add_executable(samples_tests test_maker.cpp test_ground_truth.cpp test_loader.cpp)
target_include_directories(samples_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(samples_tests PRIVATE realbrush::samples realbrush::samples_load realbrush::db
                      opencv_imgcodecs opencv_imgproc GTest::gtest GTest::gtest_main)
# The quick set, made once for all unit tests (they run as parallel processes).
set(RB_SAMPLES_QUICK_DIR ${CMAKE_CURRENT_BINARY_DIR}/quick)
add_test(NAME samples.make_quick COMMAND rb-samples make --quick --out ${RB_SAMPLES_QUICK_DIR})
set_tests_properties(samples.make_quick PROPERTIES FIXTURES_SETUP samples_quick TIMEOUT 300)
gtest_discover_tests(samples_tests TEST_PREFIX "samples." DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED samples_quick
                                ENVIRONMENT RB_SAMPLES_QUICK_DIR=${RB_SAMPLES_QUICK_DIR})

# Checks on the full set need the fixtures.
add_executable(samples_full_tests test_full_set.cpp)
target_include_directories(samples_full_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(samples_full_tests PRIVATE realbrush::samples realbrush::db
                      opencv_imgcodecs opencv_imgproc GTest::gtest GTest::gtest_main)
add_test(NAME samples.full_set COMMAND samples_full_tests --gtest_filter=FullSampleSet.*)
set_tests_properties(samples.full_set PROPERTIES FIXTURES_REQUIRED sample_photos
                     ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR} TIMEOUT 300)
add_test(NAME samples.full_library COMMAND samples_full_tests --gtest_filter=FullSampleLibrary.*)
set_tests_properties(samples.full_library PROPERTIES FIXTURES_REQUIRED sample_library
                     ENVIRONMENT REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR} TIMEOUT 300)
