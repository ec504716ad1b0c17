# The quality pass (issue 14, §5.2): ms per stroke at 150 / 400 / 1200 px, 40 px wide.
if(TARGET realbrush_runtime)
  realbrush_add_bench(bench_quality ${CMAKE_CURRENT_LIST_DIR}/bench_quality.cpp
                      ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
  target_include_directories(bench_quality PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis
                             ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis)
  target_link_libraries(bench_quality PRIVATE realbrush::runtime opencv_core opencv_imgproc)
endif()
