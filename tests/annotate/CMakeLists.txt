# tests/annotate
