# tests/runtime/geometry
