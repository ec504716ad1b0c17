# geometry part of runtime: append to RUNTIME_GEOMETRY_SOURCES
list(APPEND RUNTIME_GEOMETRY_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/polyline.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/vectorize.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/mba.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/uv.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/fold_repair.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/exemplar_data.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/geometry/interaction.cpp)
