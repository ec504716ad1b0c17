# samples/: deterministic sample-media maker. Target: realbrush_samples, rb-samples.
add_library(realbrush_samples
  src/ground_truth.cpp
)
add_library(realbrush::samples ALIAS realbrush_samples)
target_include_directories(realbrush_samples PUBLIC include PRIVATE src)
target_link_libraries(realbrush_samples
  PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
