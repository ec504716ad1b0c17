# A whole `rb-eval realism` run on one medium (minutes).
if(TARGET realbrush_eval)
  realbrush_add_bench(bench_eval ${CMAKE_CURRENT_LIST_DIR}/bench_eval.cpp)
  target_link_libraries(bench_eval PRIVATE realbrush::eval realbrush::db)
endif()
