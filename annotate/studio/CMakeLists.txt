# annotate/studio: rb-annotate-studio, the Qt6 studio on top of realbrush::annotate (which links
# no Qt). realbrush_studio is the widget library the tests drive; the executable is thin.
find_package(Qt6 6.2 COMPONENTS Widgets Concurrent)
if(NOT Qt6Widgets_FOUND OR NOT Qt6Concurrent_FOUND)
  message(STATUS "rb-annotate-studio: Qt6 Widgets/Concurrent not found (qt6-base-dev): the studio is not built")
  return()
endif()

add_library(realbrush_studio STATIC
  include/realbrush/studio/marks.hpp src/marks.cpp
  include/realbrush/studio/mark_view.hpp src/mark_view.cpp
  include/realbrush/studio/overlay_view.hpp src/overlay_view.cpp
  include/realbrush/studio/library_view.hpp src/library_view.cpp
  include/realbrush/studio/import_view.hpp src/import_view.cpp
  include/realbrush/studio/capture_view.hpp src/capture_view.cpp
  include/realbrush/studio/split_view.hpp src/split_view.cpp
  include/realbrush/studio/calibrate_view.hpp src/calibrate_view.cpp
  include/realbrush/studio/batch_view.hpp src/batch_view.cpp
  src/media_box.hpp src/media_box.cpp
  include/realbrush/studio/studio_window.hpp src/studio_window.cpp)
add_library(realbrush::studio ALIAS realbrush_studio)
set_target_properties(realbrush_studio PROPERTIES AUTOMOC ON)
target_include_directories(realbrush_studio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(realbrush_studio PUBLIC realbrush::annotate Qt6::Widgets
                      PRIVATE realbrush::capture Qt6::Concurrent opencv_imgproc)

add_executable(rb-annotate-studio main.cpp)
target_link_libraries(rb-annotate-studio PRIVATE realbrush::studio)
