# synthesis part of runtime: append to RUNTIME_SYNTHESIS_SOURCES
