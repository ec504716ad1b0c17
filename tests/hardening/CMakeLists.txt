# tests/hardening (issue 18): hostile libraries and scripts, failed runs, kills and races,
# through the command-line tools. Test names start with "hardening.".
if(NOT (TARGET rb-capture AND TARGET rb-annotate AND TARGET rb-media AND TARGET rb-paint))
  return()
endif()
set(RB_TOOLS $<TARGET_FILE:rb-capture> $<TARGET_FILE:rb-annotate> $<TARGET_FILE:rb-media> $<TARGET_FILE:rb-paint>)
foreach(case traversal outputs role_exemplar concurrent escapes)
  add_test(NAME hardening.cli.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_hardening.sh ${case} ${RB_TOOLS})
  set_tests_properties(hardening.cli.${case} PROPERTIES TIMEOUT 120)
endforeach()
# The kill -9 loop is scripts/soak.sh (`make soak`), not part of the default suite.
add_executable(hardening_tests import_test.cpp)
target_link_libraries(hardening_tests PRIVATE realbrush::capture realbrush::db GTest::gtest_main opencv_imgcodecs)
gtest_discover_tests(hardening_tests TEST_PREFIX "hardening." DISCOVERY_TIMEOUT 60)
