# db/: the media library. Targets: realbrush_db (alias realbrush::db) and the rb-media CLI.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of capture bytes
find_package(JPEG REQUIRED)  # libjpeg's warnings find JPEGs cut short (checkDecodeWork)

# Numbered migrations are embedded at build time; adding a file re-runs the glob.
file(GLOB REALBRUSH_DB_MIGRATIONS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/migrations/[0-9][0-9][0-9][0-9]_*.sql)
list(SORT REALBRUSH_DB_MIGRATIONS)
set(REALBRUSH_DB_MIGRATIONS_CPP ${CMAKE_CURRENT_BINARY_DIR}/migrations_embedded.cpp)
add_custom_command(
  OUTPUT ${REALBRUSH_DB_MIGRATIONS_CPP}
  COMMAND ${CMAKE_COMMAND} "-DOUT=${REALBRUSH_DB_MIGRATIONS_CPP}" "-DSQL_FILES=${REALBRUSH_DB_MIGRATIONS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_migrations.cmake
  DEPENDS ${REALBRUSH_DB_MIGRATIONS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_migrations.cmake
  COMMENT "Embedding db migrations"
  VERBATIM)

add_library(realbrush_db STATIC
  src/records.cpp
  src/image_codec.cpp
  src/json_fields.cpp
  src/sqlite.cpp
  src/schema.cpp
  src/library.cpp
  src/library_media.cpp
  src/library_exemplars.cpp
  src/library_transfer.cpp
  src/library_check.cpp
  src/library_digest.cpp
  ${REALBRUSH_DB_MIGRATIONS_CPP})
add_library(realbrush::db ALIAS realbrush_db)
target_include_directories(realbrush_db PUBLIC include PRIVATE src)
target_link_libraries(realbrush_db
  PUBLIC opencv_core
  PRIVATE SQLite::SQLite3 opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json OpenSSL::Crypto JPEG::JPEG)

add_executable(rb-media tools/rb_media.cpp)
target_link_libraries(rb-media PRIVATE realbrush::db CLI11::CLI11 nlohmann_json::nlohmann_json)
