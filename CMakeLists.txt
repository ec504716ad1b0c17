cmake_minimum_required(VERSION 3.25)
project(RealBrush VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(REALBRUSH_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

add_compile_options(-Wall -Wextra)
if(REALBRUSH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Only the OpenCV components we use: highgui would pull Debian's Qt5 build (FACTS.md).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs photo features2d calib3d flann ximgproc aruco videoio)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

enable_testing()
include(GoogleTest)

# Where tests and the demo find the generated sample media.
set(REALBRUSH_SAMPLES_DIR ${CMAKE_BINARY_DIR}/samples-out CACHE PATH "Generated sample media")

add_subdirectory(db)
add_subdirectory(runtime)
add_subdirectory(annotate)
add_subdirectory(eval)  # rb-eval: realism study and coverage (eval/README.md)
add_subdirectory(capture)
add_subdirectory(samples)
add_subdirectory(tests)
