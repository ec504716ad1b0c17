# runtime/app: rb-paint-app, the Qt6 painting app, on top of realbrush::runtime (which links
# no Qt). realbrush_app is the widget library the tests drive; the executable is thin.
if(NOT TARGET realbrush_runtime)
  return()
endif()
find_package(Qt6 6.2 COMPONENTS Widgets Concurrent)
if(NOT Qt6Widgets_FOUND OR NOT Qt6Concurrent_FOUND)
  message(STATUS "rb-paint-app: Qt6 Widgets/Concurrent not found (qt6-base-dev): the app is not built")
  return()
endif()

add_library(realbrush_app STATIC
  include/realbrush/app/paint_session.hpp src/paint_session.cpp
  include/realbrush/app/library_loader.hpp src/library_loader.cpp
  include/realbrush/app/canvas_view.hpp src/canvas_view.cpp
  include/realbrush/app/autosave.hpp src/autosave.cpp
  include/realbrush/app/command_line.hpp src/command_line.cpp
  include/realbrush/app/main_window.hpp src/main_window.cpp)
add_library(realbrush::app ALIAS realbrush_app)
set_target_properties(realbrush_app PROPERTIES AUTOMOC ON)
target_include_directories(realbrush_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(realbrush_app PUBLIC realbrush::runtime realbrush::export Qt6::Widgets nlohmann_json::nlohmann_json
                      PRIVATE Qt6::Concurrent opencv_imgproc opencv_imgcodecs realbrush::db)

add_executable(rb-paint-app main.cpp)
target_link_libraries(rb-paint-app PRIVATE realbrush::app)
