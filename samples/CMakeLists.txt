# samples/: deterministic sample-media maker. Targets: realbrush_samples (maker + ground-truth
# reader, no db), realbrush_samples_load (the loader, needs db), rb-samples.
add_library(realbrush_samples
  src/ground_truth.cpp
  src/render.cpp
  src/maker.cpp
)
add_library(realbrush::samples ALIAS realbrush_samples)
target_include_directories(realbrush_samples PUBLIC include PRIVATE src)
target_link_libraries(realbrush_samples
  PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)

add_library(realbrush_samples_load src/loader.cpp)
add_library(realbrush::samples_load ALIAS realbrush_samples_load)
target_link_libraries(realbrush_samples_load
  PUBLIC realbrush::samples
  PRIVATE realbrush::db nlohmann_json::nlohmann_json)

add_executable(rb-samples src/rb_samples_main.cpp)
target_link_libraries(rb-samples PRIVATE realbrush::samples_load CLI11::CLI11)

# The maker renders ~700 megapixels; unoptimised (Debug/ASan) it would take many minutes.
target_compile_options(realbrush_samples PRIVATE $<$<CONFIG:Debug>:-O2>)
