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
# One unreadable exemplar row skipped and named, its medium still painting (runtime side).
add_executable(hardening_listing_tests listing_test.cpp ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
target_include_directories(hardening_listing_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis
                           ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
target_link_libraries(hardening_listing_tests PRIVATE realbrush::runtime realbrush::db SQLite::SQLite3 nlohmann_json::nlohmann_json
                      GTest::gtest_main opencv_core opencv_imgproc)
gtest_discover_tests(hardening_listing_tests TEST_PREFIX "hardening." DISCOVERY_TIMEOUT 60)
# I/O errors and a full disk injected into every write/sync/truncate/open of the write paths.
add_executable(hardening_fault_tests fault_test.cpp fault_vfs.cpp)
target_link_libraries(hardening_fault_tests PRIVATE realbrush::capture realbrush::annotate realbrush::db SQLite::SQLite3
                      GTest::gtest_main opencv_core opencv_imgcodecs opencv_imgproc)
gtest_discover_tests(hardening_fault_tests TEST_PREFIX "hardening." DISCOVERY_TIMEOUT 60)
