# interaction part of runtime (§6: smearing and smudging): append to RUNTIME_INTERACTION_SOURCES
list(APPEND RUNTIME_INTERACTION_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/interaction/frame.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/interaction/regions.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/interaction/interaction_index.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/interaction/compose.cpp)
