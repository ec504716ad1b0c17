# runtime command-line tools (included from runtime/CMakeLists.txt when present)
if(TARGET realbrush_runtime)
  add_executable(rb-paint ${CMAKE_CURRENT_LIST_DIR}/tools/rb_paint.cpp)
  target_link_libraries(rb-paint PRIVATE realbrush::runtime CLI11::CLI11 opencv_imgcodecs opencv_imgproc)
endif()

# Export (runtime/include/realbrush/runtime/export.hpp): PNG 8/16 bit and OpenRaster through
# libzip (libzip-dev); its own library so realbrush_runtime links neither libzip nor imgcodecs.
if(TARGET realbrush_runtime)
  pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)
  add_library(realbrush_export STATIC ${CMAKE_CURRENT_LIST_DIR}/src/export/export.cpp)
  add_library(realbrush::export ALIAS realbrush_export)
  target_include_directories(realbrush_export PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
  target_link_libraries(realbrush_export PUBLIC opencv_core PRIVATE opencv_imgcodecs opencv_imgproc PkgConfig::LIBZIP)
  target_link_libraries(rb-paint PRIVATE realbrush::export)
endif()
