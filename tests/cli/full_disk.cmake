# CTest script: a failed write (a full disk, here a file-size limit: prlimit --fsize) never replaces
# a good file and always gives a non-zero exit. Each command first writes its output with no limit
# (the good file), then again under a limit smaller than the output: the command must exit
# non-zero, name the failure, leave the good file byte for byte, and leave no temporary behind.
# Run as: cmake -DFRDAC=<exe> -DOUT=<dir> -P full_disk.cmake
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
find_program(PRLIMIT prlimit REQUIRED)

# command name, output file, the command's arguments (the output path is the last one)
function(check name out)
  execute_process(COMMAND "${FRDAC}" ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT rc EQUAL 0 OR NOT EXISTS "${out}")
    message(FATAL_ERROR "${name}: the unlimited run failed (${rc}):\n${err}")
  endif()
  file(SHA256 "${out}" good)
  file(SIZE "${out}" size)
  math(EXPR limit "${size} / 2")
  execute_process(COMMAND "${PRLIMIT}" --fsize=${limit} "${FRDAC}" ${ARGN}
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  file(SHA256 "${out}" after)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${name}: exit 0 although the write could not complete (limit ${limit} of ${size} bytes)\n${err}")
  endif()
  if(NOT rc EQUAL 1)
    message(FATAL_ERROR "${name}: exit ${rc} (expected 1, a handled failure, not a signal)\n${err}")
  endif()
  if(NOT after STREQUAL good)
    message(FATAL_ERROR "${name}: the good file was replaced by a failed write")
  endif()
  if(NOT err MATCHES "File too large|write error")
    message(FATAL_ERROR "${name}: no clear error:\n${err}")
  endif()
  get_filename_component(dir "${out}" DIRECTORY)
  file(GLOB leftovers "${dir}/.*.tmp-*")
  if(leftovers)
    message(FATAL_ERROR "${name}: temporary files left behind: ${leftovers}")
  endif()
  message(STATUS "${name}: ok (limit ${limit} of ${size} bytes; good file kept)")
endfunction()

check(phantom "${OUT}/mesh.ply" phantom --triangles 2000 --out "${OUT}/mesh.ply")
check(trajectory "${OUT}/ref.csv" trajectory --ref 2 --triangles 20000 --out "${OUT}/ref.csv")
check(config "${OUT}/config.yaml" config --out "${OUT}/config.yaml")
check(camera "${OUT}/cloud.pcd" camera --triangles 2000 --width 64 --height 40 --out "${OUT}/cloud.pcd")

# The JSON result on stdout, redirected to a file that cannot grow: a lost result is a failure.
execute_process(COMMAND "${PRLIMIT}" --fsize=10 "${FRDAC}" phantom --triangles 2000
                OUTPUT_FILE "${OUT}/stdout.json" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "stdout")
  message(FATAL_ERROR "phantom with its stdout on a full disk: exit ${rc}, expected 1 naming stdout\n${err}")
endif()
message(STATUS "stdout: ok (exit 1 when the JSON result cannot be written)")

# A study whose run CSV cannot be written (the 0.75 MB phantom files fit under the 1.5 MB limit, the
# 2.5 MB per-tick CSV does not): the run fails and is listed in summary.json with the reason, the
# exit code is 1, and the process is never aborted (guards against a write failure escaping a worker thread).
file(WRITE "${OUT}/small.yaml" "phantom: {triangles: 20000}\ntimeout_s: 8\n")
execute_process(COMMAND "${PRLIMIT}" --fsize=1500000 "${FRDAC}" experiment --config "${OUT}/small.yaml"
                        --scenario dynamic-fast --method ours --runs 1 --jobs 1 --no-report --out "${OUT}/study"
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 1)
  message(FATAL_ERROR "experiment under a file-size limit: exit ${rc}, expected 1 (handled failure)\n${err}")
endif()
if(NOT EXISTS "${OUT}/study/summary.json")
  message(FATAL_ERROR "experiment under a file-size limit: no summary.json\n${err}")
endif()
file(READ "${OUT}/study/summary.json" summary)
string(JSON reason GET "${summary}" failures 0 reason)
if(NOT reason MATCHES "run1.csv: write error: File too large")
  message(FATAL_ERROR "experiment under a file-size limit: the failed run's reason does not name the write: ${reason}")
endif()
file(GLOB_RECURSE leftovers "${OUT}/study/.*.tmp-*")
if(leftovers OR EXISTS "${OUT}/study/runs/dynamic-fast/ours/run1.csv")
  message(FATAL_ERROR "experiment under a file-size limit: a partial CSV or a temporary was left: ${leftovers}")
endif()
message(STATUS "experiment: ok (exit 1, the run listed as failed: ${reason})")
