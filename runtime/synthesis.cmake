# synthesis part of runtime: append to RUNTIME_SYNTHESIS_SOURCES
list(APPEND RUNTIME_SYNTHESIS_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/color.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/chroma.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/canvas.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/svg_path.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/script.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/library_index.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/synthesis.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/painting.cpp)
