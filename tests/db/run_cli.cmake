# Runs one rb-media command and checks its exit status and output.
# -DCMD="prog|arg|arg" -DRC=<expected exit status> [-DOUT_RE=<regex on stdout>] [-DERR_RE=<regex on stderr>]
string(REPLACE "|" ";" CMD "${CMD}")
execute_process(COMMAND ${CMD} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL RC)
  message(FATAL_ERROR "exit status ${rc}, expected ${RC}\nstdout:\n${out}\nstderr:\n${err}")
endif()
if(DEFINED OUT_RE AND NOT out MATCHES "${OUT_RE}")
  message(FATAL_ERROR "stdout does not match '${OUT_RE}':\n${out}")
endif()
if(DEFINED ERR_RE AND NOT err MATCHES "${ERR_RE}")
  message(FATAL_ERROR "stderr does not match '${ERR_RE}':\n${err}")
endif()
