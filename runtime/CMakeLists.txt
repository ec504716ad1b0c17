# runtime/: the lean painting runtime (no Qt, no camera code).
# Sources are listed by part so the geometry and synthesis work can proceed side by side:
#   geometry.cmake  -> RUNTIME_GEOMETRY_SOURCES  (polylines, vectorization, u,v, exemplar data)
#   synthesis.cmake -> RUNTIME_SYNTHESIS_SOURCES (index, matching, warping, canvas, painting)
#   interaction.cmake -> RUNTIME_INTERACTION_SOURCES (smearing and smudging, §6)
set(RUNTIME_GEOMETRY_SOURCES)
set(RUNTIME_SYNTHESIS_SOURCES)
set(RUNTIME_INTERACTION_SOURCES)
include(${CMAKE_CURRENT_SOURCE_DIR}/geometry.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/synthesis.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/interaction.cmake)

if(RUNTIME_GEOMETRY_SOURCES OR RUNTIME_SYNTHESIS_SOURCES)
  add_library(realbrush_runtime STATIC ${RUNTIME_GEOMETRY_SOURCES} ${RUNTIME_SYNTHESIS_SOURCES}
              ${RUNTIME_INTERACTION_SOURCES})
  add_library(realbrush::runtime ALIAS realbrush_runtime)
  target_include_directories(realbrush_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # Lean: OpenCV core/imgproc/flann, Eigen, json, db. No Qt, no camera code.
  target_link_libraries(realbrush_runtime PUBLIC opencv_core opencv_imgproc nlohmann_json::nlohmann_json
                        PRIVATE opencv_flann Eigen3::Eigen realbrush::db)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/tools.cmake OPTIONAL)
add_subdirectory(app)  # rb-paint-app (Qt6), runtime/app/README.md
