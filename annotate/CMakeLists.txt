# annotate/: exemplar processing. Target: realbrush_annotate, rb-annotate.
add_library(realbrush_annotate STATIC
  src/photo.cpp
  src/spine.cpp
  src/shape.cpp
  src/pair.cpp
  src/footprint.cpp
  src/library.cpp
  src/overlay.cpp
  src/quality.cpp)
add_library(realbrush::annotate ALIAS realbrush_annotate)
target_include_directories(realbrush_annotate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(realbrush_annotate
  PUBLIC realbrush::runtime realbrush::db opencv_core opencv_imgproc
  PRIVATE opencv_features2d opencv_calib3d opencv_ximgproc opencv_imgcodecs nlohmann_json::nlohmann_json)

add_executable(rb-annotate tools/rb_annotate.cpp)
target_link_libraries(rb-annotate PRIVATE realbrush::annotate CLI11::CLI11 opencv_imgcodecs)
add_subdirectory(studio)  # rb-annotate-studio (Qt6)
