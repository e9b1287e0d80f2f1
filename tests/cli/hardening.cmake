# CTest script: bad input gets a clear error, a non-zero exit, and loses nothing.
#  - `camera --time nan` is refused (it used to render the rest frame and exit 0), and writes no file;
#  - `bench proximity --mesh M --trace M` is refused and leaves M as it was;
#  - `experiment` exits non-zero when its runs fail (a camera resolution the camera refuses), after
#    writing summary.json with the failed runs listed in `failures` (a 1e8-pixel camera, refused by
#    the camera and not by the study config).
# Run as: cmake -DFRDAC=<exe> -DOUT=<dir> -P hardening.cmake
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")

execute_process(COMMAND "${FRDAC}" camera --time nan --triangles 2000 --out "${OUT}/cloud.ply"
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(rc EQUAL 0 OR EXISTS "${OUT}/cloud.ply")
  message(FATAL_ERROR "camera --time nan: rc ${rc}, file written: the NaN time was not refused\n${stderr}")
endif()
if(NOT stderr MATCHES "--time must be a finite time")
  message(FATAL_ERROR "camera --time nan: no clear error:\n${stderr}")
endif()

execute_process(COMMAND "${FRDAC}" phantom --triangles 2000 --out "${OUT}/mesh.ply" RESULT_VARIABLE rc ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "phantom failed (${rc}):\n${stderr}")
endif()
file(SHA256 "${OUT}/mesh.ply" before)
execute_process(COMMAND "${FRDAC}" bench proximity --mesh "${OUT}/mesh.ply" --trace "${OUT}/../hardening/mesh.ply" --frames 1
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
file(SHA256 "${OUT}/mesh.ply" after)
if(rc EQUAL 0 OR NOT before STREQUAL after)
  message(FATAL_ERROR "bench proximity --mesh M --trace M: rc ${rc}, mesh changed: ${before} -> ${after}\n${stderr}")
endif()
if(NOT stderr MATCHES "refusing to overwrite the input")
  message(FATAL_ERROR "bench proximity --mesh M --trace M: no clear error:\n${stderr}")
endif()

file(WRITE "${OUT}/bad.yaml" "phantom: {triangles: 20000}\ncamera: {width_px: 100000, height_px: 1000}\n")
execute_process(COMMAND "${FRDAC}" experiment --config "${OUT}/bad.yaml" --scenario dynamic-fast --method ours --runs 1
                        --no-report --out "${OUT}/study"
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(rc EQUAL 0)
  message(FATAL_ERROR "experiment exited 0 although every run failed\n${stderr}")
endif()
if(NOT EXISTS "${OUT}/study/summary.json")
  message(FATAL_ERROR "experiment with failed runs wrote no summary.json (rc ${rc})\n${stderr}")
endif()
file(READ "${OUT}/study/summary.json" summary)
string(JSON nfail LENGTH "${summary}" failures)
if(NOT nfail EQUAL 1)
  message(FATAL_ERROR "summary.json lists ${nfail} failures, expected the 1 run\n${summary}")
endif()
string(JSON reason GET "${summary}" failures 0 reason)
if(reason STREQUAL "")
  message(FATAL_ERROR "the failed run has no reason")
endif()
message(STATUS "hardening: ok (failed run: ${reason})")
