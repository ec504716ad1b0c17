# tests/runtime/synthesis
