# tests/fuzz (issue 18): fuzz targets for the untrusted inputs (fuzz_target.hpp). Always built:
# fuzz_replay, which replays the committed corpus (and the seeds fuzz_make_seeds writes from
# this build's own formats) through each target as a unit test ("fuzz.replay.*"). With
# -DREALBRUSH_FUZZ=ON and clang (scripts/fuzz.sh, `make fuzz`): one libFuzzer program per
# target, fuzz_<target>.
if(NOT TARGET realbrush_runtime)
  return()
endif()
set(RB_FUZZ_TARGETS script_json svg_path derived_json cache_entry library_file record_json image_header)
set(RB_FUZZ_SOURCES registry.cpp targets_parsers.cpp targets_runtime.cpp targets_db.cpp)
set(RB_FUZZ_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/runtime/src/synthesis ${PROJECT_SOURCE_DIR}/db/src)
set(RB_FUZZ_LIBS realbrush::runtime realbrush::db nlohmann_json::nlohmann_json opencv_core)
set(RB_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(RB_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)

add_executable(fuzz_replay replay_main.cpp ${RB_FUZZ_SOURCES})
target_include_directories(fuzz_replay PRIVATE ${RB_FUZZ_INCLUDES})
target_link_libraries(fuzz_replay PRIVATE ${RB_FUZZ_LIBS})

add_executable(fuzz_make_seeds make_seeds.cpp ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis/synthetic_media.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${RB_FUZZ_INCLUDES} ${PROJECT_SOURCE_DIR}/tests/runtime/synthesis)
target_link_libraries(fuzz_make_seeds PRIVATE ${RB_FUZZ_LIBS} opencv_imgproc)

add_test(NAME fuzz.seeds COMMAND fuzz_make_seeds ${RB_FUZZ_SEEDS})
set_tests_properties(fuzz.seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
foreach(t ${RB_FUZZ_TARGETS})
  set(dirs ${RB_FUZZ_CORPUS}/${t})
  if(t STREQUAL "library_file" OR t STREQUAL "cache_entry")
    list(APPEND dirs ${RB_FUZZ_SEEDS}/${t})
  endif()
  add_test(NAME fuzz.replay.${t} COMMAND fuzz_replay ${t} ${dirs})
  set_tests_properties(fuzz.replay.${t} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 120)
endforeach()
# The fuzz framing of cache entries still matches the cache's own (real entries decode).
add_test(NAME fuzz.replay.cache_entry_seed COMMAND fuzz_replay cache_entry_seed ${RB_FUZZ_SEEDS}/cache_entry)
set_tests_properties(fuzz.replay.cache_entry_seed PROPERTIES FIXTURES_REQUIRED fuzz_seeds)

option(REALBRUSH_FUZZ "Build the libFuzzer programs (clang; scripts/fuzz.sh)" OFF)
if(REALBRUSH_FUZZ)
  set(programs)
  foreach(t ${RB_FUZZ_TARGETS})
    # db's targets link db alone (they build before the runtime does).
    if(t MATCHES "^(library_file|record_json|image_header)$")
      add_executable(fuzz_${t} libfuzzer_main.cpp registry.cpp targets_db.cpp)
      target_link_libraries(fuzz_${t} PRIVATE realbrush::db opencv_core)
    elseif(t MATCHES "^(script_json|svg_path|derived_json)$")
      # The parsers alone (a handful of runtime sources): instrumented in minutes, not the
      # whole runtime's hour on a small machine.
      if(NOT TARGET rb_fuzz_parsers)
        add_library(rb_fuzz_parsers STATIC
          ${PROJECT_SOURCE_DIR}/runtime/src/synthesis/script.cpp ${PROJECT_SOURCE_DIR}/runtime/src/synthesis/svg_path.cpp
          ${PROJECT_SOURCE_DIR}/runtime/src/synthesis/color.cpp ${PROJECT_SOURCE_DIR}/runtime/src/geometry/exemplar_data.cpp
          ${PROJECT_SOURCE_DIR}/runtime/src/geometry/polyline.cpp)
        target_include_directories(rb_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/runtime/include PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
        target_link_libraries(rb_fuzz_parsers PUBLIC nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen)
      endif()
      add_executable(fuzz_${t} libfuzzer_main.cpp registry.cpp targets_parsers.cpp)
      target_link_libraries(fuzz_${t} PRIVATE rb_fuzz_parsers)
    else()
      add_executable(fuzz_${t} libfuzzer_main.cpp registry.cpp targets_runtime.cpp)
      target_link_libraries(fuzz_${t} PRIVATE ${RB_FUZZ_LIBS})
    endif()
    target_include_directories(fuzz_${t} PRIVATE ${RB_FUZZ_INCLUDES})
    target_compile_definitions(fuzz_${t} PRIVATE RB_FUZZ_NAME=${t})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    list(APPEND programs fuzz_${t})
  endforeach()
  add_custom_target(fuzz_programs DEPENDS ${programs} fuzz_make_seeds fuzz_replay)
endif()
