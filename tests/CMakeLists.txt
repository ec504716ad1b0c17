# Tests mirror the source tree. Each folder owns its CMakeLists.txt.
# Sample media fixtures (defined in tests/samples): FIXTURES_REQUIRED sample_photos / sample_library.
foreach(dir samples db runtime/geometry runtime/synthesis runtime/interaction annotate capture eval bench hardening fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(runtime/app)  # rb-paint-app widget tests (offscreen Qt)
add_subdirectory(annotate/studio)  # rb-annotate-studio widget tests (offscreen Qt)
