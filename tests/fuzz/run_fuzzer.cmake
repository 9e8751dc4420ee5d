# SPDX-License-Identifier: MIT
# One short fuzzing run as a test: cmake -DFUZZER=… -DSEEDS=dir -DSEED_GLOB=*.json
#   [-DREGRESSIONS=dir] [-DDICT=file] -DWORK=scratch -DRUNS=N -P run_fuzzer.cmake
# Copies the seeds into a fresh scratch corpus (libFuzzer adds what it finds there; the sources
# stay untouched), first replays every file in REGRESSIONS, then runs RUNS inputs from the corpus
# with a fixed seed. Fails on any finding (libFuzzer's exit code is then non-zero).
foreach(v FUZZER SEEDS SEED_GLOB WORK RUNS)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_fuzzer.cmake: -D${v}=… missing")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/corpus ${WORK}/artifacts)
file(GLOB seeds ${SEEDS}/${SEED_GLOB})
list(LENGTH seeds count)
if(count EQUAL 0)
  message(FATAL_ERROR "run_fuzzer.cmake: no seeds ${SEEDS}/${SEED_GLOB}")
endif()
file(COPY ${seeds} DESTINATION ${WORK}/corpus)
set(options -artifact_prefix=${WORK}/artifacts/ -seed=1 -max_len=4096 -timeout=10 -rss_limit_mb=2048)
if(DEFINED DICT)
  list(APPEND options -dict=${DICT})
endif()

if(DEFINED REGRESSIONS)
  file(GLOB cases ${REGRESSIONS}/*)
  list(FILTER cases EXCLUDE REGEX "/[.][^/]*$")
  if(cases)
    execute_process(COMMAND ${FUZZER} ${options} ${cases} RESULT_VARIABLE code)
    if(NOT code EQUAL 0)
      message(FATAL_ERROR "a regression case fails (exit ${code}): ${cases}")
    endif()
    list(LENGTH cases n)
    message(STATUS "${n} regression case(s) pass")
  endif()
endif()

execute_process(COMMAND ${FUZZER} ${options} -runs=${RUNS} ${WORK}/corpus RESULT_VARIABLE code)
if(NOT code EQUAL 0)
  message(FATAL_ERROR "fuzzing found a problem (exit ${code}); the input is in ${WORK}/artifacts/")
endif()
