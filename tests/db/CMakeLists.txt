# tests/db: the media library. Test names start with "db.".
add_executable(db_tests
  test_main_helpers.cpp
  test_images.cpp
  test_library.cpp
  test_migrations.cpp
  test_hostile_files.cpp
  test_concurrency.cpp
  test_transfer.cpp
  test_hardening.cpp
  test_open_check.cpp)
# Private headers (migrations.hpp) let fixtures build old-version files with the old SQL.
target_include_directories(db_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../db/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(db_tests PRIVATE realbrush::db SQLite::SQLite3 opencv_imgcodecs opencv_imgproc
                      GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_definitions(db_tests PRIVATE REALBRUSH_BAD_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/../data/bad")
gtest_discover_tests(db_tests TEST_PREFIX "db." DISCOVERY_TIMEOUT 60)

# rb-media CLI smoke tests: exit codes and output of each subcommand on fixture libraries.
add_executable(db_make_cli_fixture make_cli_fixture.cpp test_main_helpers.cpp)
target_include_directories(db_make_cli_fixture PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../../db/src)
target_link_libraries(db_make_cli_fixture PRIVATE realbrush::db SQLite::SQLite3 opencv_imgcodecs)
set(RB_CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli)
add_test(NAME db.cli.fixture COMMAND db_make_cli_fixture ${RB_CLI_DIR})
set_tests_properties(db.cli.fixture PROPERTIES FIXTURES_SETUP db_cli)

function(rb_media_test name rc)
  cmake_parse_arguments(T "" "OUT;ERR" "" ${ARGN})
  # "|" separates the command's words: add_test would split a ";" list into its own arguments.
  list(JOIN T_UNPARSED_ARGUMENTS "|" words)
  set(args "-DCMD=$<TARGET_FILE:rb-media>|${words}" -DRC=${rc})
  if(DEFINED T_OUT)
    list(APPEND args "-DOUT_RE=${T_OUT}")
  endif()
  if(DEFINED T_ERR)
    list(APPEND args "-DERR_RE=${T_ERR}")
  endif()
  add_test(NAME db.cli.${name} COMMAND ${CMAKE_COMMAND} ${args} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  set_tests_properties(db.cli.${name} PROPERTIES FIXTURES_REQUIRED db_cli)
endfunction()

rb_media_test(list_shows_counts_by_role_and_state 0 list ${RB_CLI_DIR}/good.rblib
              OUT "oil +1 +4 \\(1 annotated, 3 extracted\\) +1 \\(1 failed\\) +0")
rb_media_test(list_of_garbage_fails 1 list ${CMAKE_CURRENT_SOURCE_DIR}/../data/bad/truncated.png
              ERR "^rb-media: .*truncated.png is not a RealBrush library")
rb_media_test(list_of_missing_file_fails 1 list ${RB_CLI_DIR}/missing.rblib ERR "no such file")
rb_media_test(no_subcommand_is_usage 2)
rb_media_test(unknown_option_is_usage 2 list --bogus ${RB_CLI_DIR}/good.rblib)
rb_media_test(help_exits_zero 0 check --help OUT "integrity")
rb_media_test(info_shows_schema_and_media 0 info ${RB_CLI_DIR}/good.rblib oil
              OUT "schema version: [0-9]+.*medium 'oil'.*failed: +oil-smear-0: no crossing found")
rb_media_test(check_good_library_passes 0 check ${RB_CLI_DIR}/good.rblib ERR "ok")
rb_media_test(check_broken_blob_fails_listing_it 1 check ${RB_CLI_DIR}/broken.rblib
              OUT "exemplar 2 'oil-shape-0': derived 'crop'.*does not decode" ERR "rb-media: .*1 problem")
rb_media_test(delete_without_yes_refuses 1 delete ${RB_CLI_DIR}/good.rblib charcoal ERR "--yes")
rb_media_test(import_clash_refused 1 import ${RB_CLI_DIR}/good.rblib ${RB_CLI_DIR}/other.rblib
              ERR "medium 'oil' already exists")
rb_media_test(export_writes_new_file 0 export ${RB_CLI_DIR}/good.rblib oil ${RB_CLI_DIR}/out.rblib)
set_tests_properties(db.cli.export_writes_new_file PROPERTIES DEPENDS "db.cli.delete_without_yes_refuses")
rb_media_test(export_to_existing_fails 1 export ${RB_CLI_DIR}/good.rblib oil ${RB_CLI_DIR}/other.rblib
              ERR "already exists")
# An older file: read-only tools name the upgrade; upgrade migrates it once, then says so.
rb_media_test(list_of_older_library_names_the_upgrade 1 list ${RB_CLI_DIR}/old.rblib
              ERR "old.rblib: schema version [0-9]+ is older than [0-9]+. run 'rb-media upgrade .*old.rblib' once")
rb_media_test(upgrade_migrates_an_older_library 0 upgrade ${RB_CLI_DIR}/old.rblib
              OUT "old.rblib: upgraded from schema version [0-9]+ to [0-9]+ \\(the old file is kept as .*old.rblib.v[0-9]+-backup\\)")
set_tests_properties(db.cli.upgrade_migrates_an_older_library PROPERTIES DEPENDS db.cli.list_of_older_library_names_the_upgrade)
rb_media_test(upgrade_twice_says_it_is_current 0 upgrade ${RB_CLI_DIR}/old.rblib OUT "already at schema version [0-9]+")
set_tests_properties(db.cli.upgrade_twice_says_it_is_current PROPERTIES DEPENDS db.cli.upgrade_migrates_an_older_library)
rb_media_test(list_after_upgrade_works 0 list ${RB_CLI_DIR}/old.rblib)
set_tests_properties(db.cli.list_after_upgrade_works PROPERTIES DEPENDS db.cli.upgrade_twice_says_it_is_current)

# Mutating commands run on a copy made by the fixture step, in order.
rb_media_test(import_with_rename_merges 0 import ${RB_CLI_DIR}/good.rblib ${RB_CLI_DIR}/other.rblib --rename
              OUT "imported 'oil \\(2\\)'")
rb_media_test(rename_medium 0 rename ${RB_CLI_DIR}/good.rblib "oil (2)" "oil-copy" OUT "renamed")
rb_media_test(delete_with_yes 0 delete ${RB_CLI_DIR}/good.rblib oil-copy --yes OUT "deleted medium 'oil-copy'")
rb_media_test(list_after_changes 0 list ${RB_CLI_DIR}/good.rblib OUT "charcoal.*\noil ")
rb_media_test(create_new_file 0 create ${RB_CLI_DIR}/new.rblib OUT "created")
rb_media_test(create_existing_fails 1 create ${RB_CLI_DIR}/good.rblib ERR "already exists")
set_tests_properties(db.cli.import_with_rename_merges PROPERTIES
  DEPENDS "db.cli.import_clash_refused;db.cli.export_writes_new_file;db.cli.export_to_existing_fails;db.cli.list_shows_counts_by_role_and_state;db.cli.info_shows_schema_and_media;db.cli.check_good_library_passes")
set_tests_properties(db.cli.rename_medium PROPERTIES DEPENDS db.cli.import_with_rename_merges)
set_tests_properties(db.cli.delete_with_yes PROPERTIES DEPENDS db.cli.rename_medium)
set_tests_properties(db.cli.list_after_changes PROPERTIES DEPENDS db.cli.delete_with_yes)

# Managing what split made (issue 12): list, accept a suspect one, delete a wrong one.
rb_media_test(exemplars_lists_names_roles_states_and_quality 0 exemplars ${RB_CLI_DIR}/split.rblib --medium ink
              OUT "sheet-01 +shape +extracted +spine 4% ribs 0x reach 97% folds 0.0% repair 0.01.*sheet-02 +shape +suspect .*spine runs 41% of the stroke's width off.*sheet-03 +shape +failed +- +stroke: stroke is cut")
rb_media_test(list_counts_suspect_apart 0 list ${RB_CLI_DIR}/split.rblib OUT "ink +1 +3 \\(1 extracted, 1 suspect, 1 failed\\)")
rb_media_test(info_names_the_suspect 0 info ${RB_CLI_DIR}/split.rblib ink OUT "suspect: +sheet-02: spine runs 41%")
rb_media_test(exemplars_of_unknown_medium_fails 1 exemplars ${RB_CLI_DIR}/split.rblib --medium oil ERR "no medium named 'oil'")
rb_media_test(accept_exemplar_makes_it_extracted 0 accept-exemplar ${RB_CLI_DIR}/split.rblib sheet-02
              OUT "accepted suspect exemplar 'sheet-02'")
rb_media_test(accept_twice_is_refused 1 accept-exemplar ${RB_CLI_DIR}/split.rblib sheet-02 ERR "is not suspect")
rb_media_test(exemplars_shows_the_accepted_one 0 exemplars ${RB_CLI_DIR}/split.rblib
              OUT "sheet-02 +shape +extracted \\(accepted suspect\\) .*spine runs 41%")
rb_media_test(delete_exemplar_removes_one 0 delete-exemplar ${RB_CLI_DIR}/split.rblib sheet-03
              OUT "deleted exemplar 'sheet-03' of medium 'ink'")
rb_media_test(delete_exemplar_of_unknown_name_fails 1 delete-exemplar ${RB_CLI_DIR}/split.rblib sheet-03
              ERR "no exemplar named 'sheet-03'")
rb_media_test(list_after_delete_exemplar 0 list ${RB_CLI_DIR}/split.rblib OUT "ink +1 +2 \\(2 extracted\\)")
set_tests_properties(db.cli.accept_exemplar_makes_it_extracted PROPERTIES
  DEPENDS "db.cli.exemplars_lists_names_roles_states_and_quality;db.cli.list_counts_suspect_apart;db.cli.info_names_the_suspect")
set_tests_properties(db.cli.accept_twice_is_refused PROPERTIES DEPENDS db.cli.accept_exemplar_makes_it_extracted)
set_tests_properties(db.cli.exemplars_shows_the_accepted_one PROPERTIES DEPENDS db.cli.accept_twice_is_refused)
set_tests_properties(db.cli.delete_exemplar_removes_one PROPERTIES DEPENDS db.cli.exemplars_shows_the_accepted_one)
set_tests_properties(db.cli.delete_exemplar_of_unknown_name_fails PROPERTIES DEPENDS db.cli.delete_exemplar_removes_one)
set_tests_properties(db.cli.list_after_delete_exemplar PROPERTIES DEPENDS db.cli.delete_exemplar_of_unknown_name_fails)
