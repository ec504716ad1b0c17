# Extraction benchmarks (annotate): time per exemplar on a camera-size photo, one core.
if(TARGET realbrush_annotate)
  realbrush_add_bench(bench_extract ${CMAKE_CURRENT_LIST_DIR}/bench_extract.cpp)
  target_link_libraries(bench_extract PRIVATE realbrush::annotate realbrush_test_smudge opencv_imgproc)
endif()
