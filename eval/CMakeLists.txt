# eval/: the automatic realism study (paper §7, Table 1) and a library's coverage report.
# Target: realbrush_eval (alias realbrush::eval), tool rb-eval. Depends on runtime and db
# (public headers); the tool also draws the capture sheet with realbrush::capture.
add_library(realbrush_eval STATIC src/observer.cpp src/realism.cpp src/interaction_study.cpp src/coverage.cpp
            src/report.cpp)
add_library(realbrush::eval ALIAS realbrush_eval)
target_include_directories(realbrush_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(realbrush_eval PUBLIC realbrush::runtime realbrush::db opencv_core opencv_imgproc
                      PRIVATE opencv_imgcodecs nlohmann_json::nlohmann_json)

add_executable(rb-eval tools/rb_eval.cpp)
target_link_libraries(rb-eval PRIVATE realbrush::eval realbrush::capture CLI11::CLI11 opencv_imgcodecs
                      nlohmann_json::nlohmann_json)
