# Turns db/migrations/NNNN_*.sql into a C++ source of raw string literals, so the library
# carries its schema and needs no files at run time. Run with -DOUT=... -DSQL_FILES=a;b;c
# (sorted; the file number is the schema version it produces).
set(body "")
set(expected 1)
foreach(f IN LISTS SQL_FILES)
  get_filename_component(name ${f} NAME)
  string(REGEX MATCH "^([0-9]+)_" _ ${name})
  math(EXPR num "${CMAKE_MATCH_1}")
  if(NOT num EQUAL expected)
    message(FATAL_ERROR "migration ${name}: expected step ${expected}")
  endif()
  file(READ ${f} sql)
  if(sql MATCHES "\\)rbsql\"")
    message(FATAL_ERROR "migration ${name} contains the raw-string delimiter")
  endif()
  string(APPEND body "    {${num}, \"${name}\", R\"rbsql(${sql})rbsql\"},\n")
  math(EXPR expected "${expected} + 1")
endforeach()
file(WRITE ${OUT}.tmp "// Generated from db/migrations by embed_migrations.cmake. Do not edit.
#include \"migrations.hpp\"

namespace realbrush::db::detail {

const std::vector<Migration>& migrations() {
  static const std::vector<Migration> all = {
${body}  };
  return all;
}

}  // namespace realbrush::db::detail
")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
file(REMOVE ${OUT}.tmp)
