# tests/eval: the realism study's observer on synthetic strokes; rb-eval on the sample media.
add_executable(test_eval observer_test.cpp coverage_test.cpp interaction_study_test.cpp)
target_link_libraries(test_eval PRIVATE realbrush::eval opencv_imgproc GTest::gtest_main)
gtest_discover_tests(test_eval TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# rb-eval end to end on the extracted sample media (fixture sample_extracted): a short study
# on eight oil targets must catch the filter (>= 95%); coverage against the demo script's
# strokes must find a gap and suggest strokes.
add_test(NAME eval.cli.realism_sample_oil
         COMMAND rb-eval realism ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --medium oil --study shape --max-targets 8 --trials 4
                 -o ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(eval.cli.realism_sample_oil PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "filter +(9[5-9]|100)\\.[0-9]% \\[")
add_test(NAME eval.cli.coverage_sample_oil
         COMMAND rb-eval coverage ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --medium oil
                 --paths ${PROJECT_SOURCE_DIR}/runtime/scripts/demo.json -o ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(eval.cli.coverage_sample_oil PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "photograph #1: ")
add_test(NAME eval.cli.unknown_medium
         COMMAND rb-eval realism ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --medium nosuch -o ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(eval.cli.unknown_medium PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "rb-eval: .*nosuch")

# The smear and smudge rows (Table 1's studies 2 and 3) on five sample pairs each: the filter
# (the pair's region in one flat value) must be caught; the control is printed beside it.
add_test(NAME eval.cli.smear_sample_oil
         COMMAND rb-eval realism ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --medium oil --study smear --max-targets 5
                 --trials 4 -o ${CMAKE_CURRENT_BINARY_DIR}/out-smear)
set_tests_properties(eval.cli.smear_sample_oil PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "filter +(9[0-9]|100)\\.[0-9]% \\[")
add_test(NAME eval.cli.smudge_sample_charcoal
         COMMAND rb-eval realism ${REALBRUSH_SAMPLES_DIR}/extracted.rblib --medium charcoal --study smudge
                 --max-targets 5 --trials 4 -o ${CMAKE_CURRENT_BINARY_DIR}/out-smudge)
set_tests_properties(eval.cli.smudge_sample_charcoal PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "filter +(9[0-9]|100)\\.[0-9]% \\[")
