# tests/annotate
add_library(realbrush_test_smudge STATIC synthetic_smudge.cpp)  # also used by tests/bench
target_link_libraries(realbrush_test_smudge PUBLIC realbrush::db opencv_core)
target_include_directories(realbrush_test_smudge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
add_executable(test_annotate extract_test.cpp)
target_link_libraries(test_annotate PRIVATE realbrush::annotate realbrush::db realbrush_test_smudge GTest::gtest_main
                      opencv_imgproc)
gtest_discover_tests(test_annotate TEST_PREFIX "annotate." DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# Against the sample media's ground truth (needs the sample fixtures).
add_executable(test_annotate_samples samples_test.cpp)
target_link_libraries(test_annotate_samples PRIVATE realbrush::annotate realbrush::db realbrush::samples
                      GTest::gtest_main opencv_imgproc)
add_test(NAME annotate.samples_ground_truth COMMAND test_annotate_samples)
set_tests_properties(annotate.samples_ground_truth PROPERTIES FIXTURES_REQUIRED sample_library
                     ENVIRONMENT "REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR}" TIMEOUT 1500)

# Extracted copy of the sample library for the synthesis tests (FIXTURES_REQUIRED sample_extracted).
add_test(NAME annotate.extract_samples
         COMMAND ${CMAKE_COMMAND} -DRB_ANNOTATE=$<TARGET_FILE:rb-annotate> -DDIR=${REALBRUSH_SAMPLES_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/extract_samples.cmake)
set_tests_properties(annotate.extract_samples PROPERTIES FIXTURES_REQUIRED sample_library
                     FIXTURES_SETUP sample_extracted TIMEOUT 600)

# An overlay for every extracted sample exemplar (rb-annotate show --all): none may fail
# (five wide smudge crops once aborted on the feature panel). Look at them in this folder.
add_test(NAME annotate.show_every_sample_exemplar
         COMMAND rb-annotate show ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --all -o ${CMAKE_CURRENT_BINARY_DIR}/overlays)
set_tests_properties(annotate.show_every_sample_exemplar PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "wrote [1-9][0-9]* overlays, 0 failed")

# Real flat-brush strokes (crops of the MIT scans, tests/data/real-strokes): spines marked by
# hand against the suggestion; real_strokes_eval prints the figures and draws overlays.
add_executable(real_strokes_eval real_strokes_eval.cpp)
target_link_libraries(real_strokes_eval PRIVATE realbrush::annotate nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
add_executable(test_annotate_real real_strokes_test.cpp)
target_link_libraries(test_annotate_real PRIVATE realbrush::annotate nlohmann_json::nlohmann_json GTest::gtest_main
                      opencv_imgcodecs opencv_imgproc)
target_compile_definitions(test_annotate_real PRIVATE RB_REAL_STROKES_DIR="${PROJECT_SOURCE_DIR}/tests/data/real-strokes")
add_test(NAME annotate.real_strokes_spines COMMAND test_annotate_real)
set_tests_properties(annotate.real_strokes_spines PROPERTIES TIMEOUT 400)

# The same over the whole sheets at full resolution, where ../shared is (not in a user's clone).
set(RB_REAL_SHEETS ${PROJECT_SOURCE_DIR}/../shared/data/real/sheets)
if(EXISTS ${RB_REAL_SHEETS}/flatbrush-ink-400dpi.jpg)
  add_test(NAME annotate.real_sheets_spines_eval
           COMMAND real_strokes_eval ${PROJECT_SOURCE_DIR}/tests/data/real-strokes --sheets ${RB_REAL_SHEETS}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/real-sheet-spines)
  set_tests_properties(annotate.real_sheets_spines_eval PROPERTIES LABELS real TIMEOUT 600)
endif()

# Issue 3's spine bar on the sample media without a whole extraction (a development aid):
#   sample_spines_eval $REALBRUSH_SAMPLES_DIR
add_executable(sample_spines_eval sample_spines_eval.cpp)
target_link_libraries(sample_spines_eval PRIVATE realbrush::annotate realbrush::samples nlohmann_json::nlohmann_json
                      opencv_imgcodecs opencv_imgproc)
