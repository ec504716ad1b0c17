# synthesis part of runtime: append to RUNTIME_SYNTHESIS_SOURCES
list(APPEND RUNTIME_SYNTHESIS_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/color.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/chroma.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/canvas.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/svg_path.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/script.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/library_index.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/synthesis.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/quality_pass.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/painting.cpp)
# The index cache (src/synthesis/index_cache.hpp) names its entries by the source of the code
# that prepares exemplars: cmake re-runs when one of these changes, so an edited
# prepareFromImages never reads an entry an older build wrote.
list(APPEND RUNTIME_SYNTHESIS_SOURCES ${CMAKE_CURRENT_LIST_DIR}/src/synthesis/index_cache.cpp)
set(RUNTIME_INDEX_HASHED)
foreach(f synthesis/library_index.cpp synthesis/index_data.hpp synthesis/index_cache.cpp synthesis/index_cache.hpp
          synthesis/chroma.cpp synthesis/chroma.hpp geometry/exemplar_data.cpp geometry/polyline.cpp geometry/internal.hpp
          interaction/interaction_index.cpp interaction/interaction_data.hpp interaction/frame.cpp)
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/src/${f})
    list(APPEND RUNTIME_INDEX_HASHED ${CMAKE_CURRENT_LIST_DIR}/src/${f})
  endif()
endforeach()
set(RUNTIME_INDEX_HASH "")
foreach(f ${RUNTIME_INDEX_HASHED})
  file(SHA256 ${f} h)
  string(APPEND RUNTIME_INDEX_HASH ${h})
endforeach()
string(SHA256 RUNTIME_INDEX_HASH "${RUNTIME_INDEX_HASH}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${RUNTIME_INDEX_HASHED})
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/src/synthesis/index_cache.cpp PROPERTIES
                            COMPILE_DEFINITIONS "REALBRUSH_INDEX_SOURCE_HASH=\"${RUNTIME_INDEX_HASH}\"")
