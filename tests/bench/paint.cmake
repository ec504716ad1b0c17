# Painting benchmarks: ms per stroke (short / typical / long, 1000^2 and 8192^2 canvases),
# index load, and the recorded 30-second tablet session replayed (skipped when absent).
if(TARGET realbrush_runtime)
  realbrush_add_bench(bench_paint ${CMAKE_CURRENT_LIST_DIR}/bench_paint.cpp
                      ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
  target_include_directories(bench_paint PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src/synthesis
                             ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis)
  target_link_libraries(bench_paint PRIVATE realbrush::runtime realbrush::db opencv_core opencv_imgproc)
endif()
