# tests/eval: the realism study's observer on synthetic strokes; rb-eval on the sample media.
add_executable(test_eval observer_test.cpp coverage_test.cpp)
target_link_libraries(test_eval PRIVATE realbrush::eval opencv_imgproc GTest::gtest_main)
gtest_discover_tests(test_eval TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
