# capture/: capture-and-calibration studio. Target: realbrush_capture (alias realbrush::capture), rb-capture.
# Camera libraries stay private: public headers carry no libgphoto2, V4L2 or libraw types.
# The library needs db/'s implementation; until it exists the studio is skipped, not broken.
if(NOT TARGET realbrush::db)
  message(STATUS "capture: realbrush::db not defined yet; skipping realbrush_capture")
  return()
endif()
pkg_check_modules(GPHOTO2 REQUIRED IMPORTED_TARGET libgphoto2)
pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
pkg_check_modules(LIBRAW REQUIRED IMPORTED_TARGET libraw_r)
pkg_check_modules(LIBEXIF REQUIRED IMPORTED_TARGET libexif)
find_package(TIFF REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 for duplicate detection, as db/ computes it

add_library(realbrush_capture STATIC
  src/camera.cpp
  src/fake_camera.cpp
  src/gphoto2_camera.cpp
  src/v4l2_camera.cpp
  src/decode.cpp
  src/import.cpp
  src/calibration.cpp
  src/sheet.cpp
  src/split.cpp
)
add_library(realbrush::capture ALIAS realbrush_capture)
target_include_directories(realbrush_capture
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(realbrush_capture
  PUBLIC realbrush::db opencv_core opencv_imgproc
  PRIVATE opencv_imgcodecs opencv_calib3d opencv_aruco
          PkgConfig::GPHOTO2 PkgConfig::LIBV4L2 PkgConfig::LIBRAW PkgConfig::LIBEXIF TIFF::TIFF OpenSSL::Crypto
          nlohmann_json::nlohmann_json Threads::Threads)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/rb_capture.cpp)
  add_executable(rb-capture tools/rb_capture.cpp)
  target_link_libraries(rb-capture PRIVATE realbrush::capture CLI11::CLI11 opencv_imgcodecs
                        nlohmann_json::nlohmann_json)
endif()
