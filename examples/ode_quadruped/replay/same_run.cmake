# Recording a pose log must not change the run: runs the same command with
# and without --poses and compares the JSON summaries (timing aside, which
# differs between any two runs). The log it writes is the browser test's.
# cmake -DBIN=hurdle_quadruped -DWORK=dir -P same_run.cmake
set(args learn-fixed --trials 3 --seed 1 -q)
file(MAKE_DIRECTORY ${WORK})
file(REMOVE ${WORK}/plain.json ${WORK}/poses.json ${WORK}/run.poses.gz)
execute_process(COMMAND ${BIN} ${args} --json ${WORK}/plain.json RESULT_VARIABLE rc1 OUTPUT_QUIET)
execute_process(COMMAND ${BIN} ${args} --json ${WORK}/poses.json --poses ${WORK}/run.poses.gz
                RESULT_VARIABLE rc2 OUTPUT_VARIABLE out2)
if(NOT rc1 STREQUAL rc2)
  message(FATAL_ERROR "exit ${rc1} without --poses, ${rc2} with it")
endif()
if(NOT EXISTS ${WORK}/run.poses.gz)
  message(FATAL_ERROR "--poses wrote no file")
endif()
if(NOT out2 MATCHES "poses: .*run.poses.gz")
  message(FATAL_ERROR "the run does not say where its pose log is:\n${out2}")
endif()
file(READ ${WORK}/plain.json a)
file(READ ${WORK}/poses.json b)
string(JSON a REMOVE "${a}" timing)
string(JSON b REMOVE "${b}" timing)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "the summaries differ with --poses:\n${a}\n---\n${b}")
endif()
file(SIZE ${WORK}/run.poses.gz size)
message(STATUS "same summary with and without --poses; pose log ${size} bytes")
