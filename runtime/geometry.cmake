# geometry part of runtime: append to RUNTIME_GEOMETRY_SOURCES
