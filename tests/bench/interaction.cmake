# Interaction benchmarks (§6): ms per paint stroke smearing into 0/1/4/10 overlap regions,
# ms per smudge, and a 2,000-stroke mixed-media painting replayed (first vs last 200 strokes).
# Need the extracted sample library; each benchmark skips with an error naming it otherwise.
if(TARGET realbrush_runtime)
  realbrush_add_bench(bench_interaction ${CMAKE_CURRENT_LIST_DIR}/bench_interaction.cpp)
  target_link_libraries(bench_interaction PRIVATE realbrush::runtime realbrush::db opencv_core)
endif()
