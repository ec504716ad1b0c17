# tests/capture
