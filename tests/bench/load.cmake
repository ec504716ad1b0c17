# Library load benchmarks (issue 17): read-only open, one medium's shape index from the
# index cache (warm) and from the library itself (cold), the digests that key the cache,
# and a medium with its smear/smudge pairs as rb-paint loads it. Need the extracted sample
# library (REALBRUSH_BENCH_LIBRARY overrides); each benchmark skips with an error otherwise.
if(TARGET realbrush_runtime)
  realbrush_add_bench(bench_load ${CMAKE_CURRENT_LIST_DIR}/bench_load.cpp)
  target_link_libraries(bench_load PRIVATE realbrush::runtime realbrush::db opencv_core)
endif()
