# tests/db: the media library. Test names start with "db.".
add_executable(db_tests
  test_main_helpers.cpp
  test_images.cpp
  test_library.cpp
  test_migrations.cpp
  test_hostile_files.cpp
  test_concurrency.cpp
  test_transfer.cpp)
# Private headers (migrations.hpp) let fixtures build old-version files with the old SQL.
target_include_directories(db_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../db/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(db_tests PRIVATE realbrush::db SQLite::SQLite3 opencv_imgcodecs opencv_imgproc
                      GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_definitions(db_tests PRIVATE REALBRUSH_BAD_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/../data/bad")
gtest_discover_tests(db_tests TEST_PREFIX "db." DISCOVERY_TIMEOUT 60)
