# samples.load: a fresh samples.rblib from the generated photos (ctest -P script).
file(REMOVE "${DIR}/samples.rblib" "${DIR}/samples.rblib-wal" "${DIR}/samples.rblib-shm")
execute_process(COMMAND "${RB_SAMPLES}" load --samples "${DIR}" --library "${DIR}/samples.rblib"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "rb-samples load failed (${rc})")
endif()
