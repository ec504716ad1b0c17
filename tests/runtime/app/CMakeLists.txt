# tests/runtime/app: rb-paint-app driven through its widgets (Qt offscreen). ctest prefix "app."
if(TARGET realbrush_app)
  find_package(Qt6 6.2 COMPONENTS Test)
endif()
if(TARGET realbrush_app AND Qt6Test_FOUND)
  add_library(app_test_support STATIC app_test_support.cpp app_test_main.cpp)
  target_compile_definitions(app_test_support PUBLIC REALBRUSH_APP_SHOTS_DIR="${CMAKE_CURRENT_BINARY_DIR}/shots")
  target_link_libraries(app_test_support PUBLIC realbrush::app Qt6::Test GTest::gtest opencv_imgproc)

  # On the synthetic test media, in memory: needs no fixture.
  add_executable(app_tests app_synthetic_test.cpp app_zoom_test.cpp app_painter_test.cpp app_crash_test.cpp app_layers_test.cpp synthetic_library.cpp ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
  target_include_directories(app_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis
                             ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_link_libraries(app_tests PRIVATE app_test_support opencv_imgcodecs PkgConfig::LIBZIP)

  # The app killed at random moments (app_crash_test.cpp): this is what gets killed. Its own
  # main, so it is linked without app_test_main.cpp.
  add_executable(app_crash_child app_crash_child.cpp app_test_support.cpp synthetic_library.cpp
                 ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
  target_include_directories(app_crash_child PRIVATE ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis
                             ${PROJECT_SOURCE_DIR}/runtime/src/synthesis)
  target_compile_definitions(app_crash_child PRIVATE REALBRUSH_APP_SHOTS_DIR="${CMAKE_CURRENT_BINARY_DIR}/shots")
  target_link_libraries(app_crash_child PRIVATE realbrush::app Qt6::Test opencv_imgproc)
  target_compile_definitions(app_tests PRIVATE APP_CRASH_CHILD="$<TARGET_FILE:app_crash_child>")
  add_dependencies(app_tests app_crash_child)
  gtest_discover_tests(app_tests TEST_PREFIX "app." DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen TIMEOUT 300)

  # The command line through a real QApplication per case (its own main: no shared app).
  add_executable(app_cli_tests app_cli_test.cpp)
  target_link_libraries(app_cli_tests PRIVATE realbrush::app GTest::gtest)
  gtest_discover_tests(app_cli_tests TEST_PREFIX "app." DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen TIMEOUT 60)

  # On the extracted sample media: needs the sample_extracted fixture; compares with rb-paint.
  add_executable(app_sample_tests app_sample_test.cpp)
  target_compile_definitions(app_sample_tests PRIVATE RB_PAINT="$<TARGET_FILE:rb-paint>")
  target_link_libraries(app_sample_tests PRIVATE app_test_support opencv_imgcodecs PkgConfig::LIBZIP)
  add_dependencies(app_sample_tests rb-paint)
  add_test(NAME app.OnSampleMedia COMMAND app_sample_tests)
  set_tests_properties(app.OnSampleMedia PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 600
                       ENVIRONMENT "QT_QPA_PLATFORM=offscreen;REALBRUSH_SAMPLES_DIR=${REALBRUSH_SAMPLES_DIR}")

  add_test(NAME app.HelpDescribesTheCommandLine COMMAND rb-paint-app --help)
  set_tests_properties(app.HelpDescribesTheCommandLine PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen
                       PASS_REGULAR_EXPRESSION "\\[LIBRARY\\](.|\n)*--size <WxH>(.|\n)*--background <PHOTO>(.|\n)*--open <SCRIPT>(.|\n)*--session <SCRIPT>")
  add_test(NAME app.BadSizeIsRefused COMMAND rb-paint-app --size 0x5)
  set_tests_properties(app.BadSizeIsRefused PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen
                       PASS_REGULAR_EXPRESSION "--size 0x5: expected WxH")
endif()

# End to end through a real X server: xdotool drags, Ctrl+S through the file dialog, rb-paint
# renders the saved script. Registered only where xvfb-run, xauth and xdotool are installed.
find_program(XVFB_RUN xvfb-run)
find_program(XAUTH xauth)
find_program(XDOTOOL xdotool)
if(TARGET rb-paint-app AND XVFB_RUN AND XAUTH AND XDOTOOL)
  add_test(NAME app.EndToEndUnderXvfb
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1024x768x24" ${CMAKE_CURRENT_SOURCE_DIR}/e2e_xvfb.sh
                   $<TARGET_FILE:rb-paint-app> $<TARGET_FILE:rb-paint> ${REALBRUSH_SAMPLES_DIR}/extracted.rblib
                   ${CMAKE_CURRENT_BINARY_DIR}/e2e)
  set_tests_properties(app.EndToEndUnderXvfb PROPERTIES FIXTURES_REQUIRED sample_extracted TIMEOUT 180
                       PASS_REGULAR_EXPRESSION "e2e: 1 stroke painted through X")
endif()
