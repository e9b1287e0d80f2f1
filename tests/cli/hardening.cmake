# CTest script: bad input gets a clear error, a non-zero exit, and loses nothing.
#  - `camera --time nan` is refused, and writes no file;
#  - `bench proximity --mesh M --trace M` is refused and leaves M as it was;
#  - config values the simulator cannot run (width_px 100000, haptic_rate_hz 1e9) are refused by
#    the validation instead of failing every run;
#  - a study directory is never mixed: a non-empty --out is refused (its files untouched) unless
#    --force, which clears the old runs; a non-empty directory that holds no study is refused even
#    with --force;
#  - an --out with a quote and `;` in it reaches the report as a path, never as a command;
#  - numeric options are checked in their real type and range (no wrap-around, no silent default);
#  - special files (directory, FIFO, character device) are refused by the loaders, and a YAML key
#    given twice is an error;
#  - the deformed phantom does not intersect itself, and `phantom` does not claim "watertight" for a
#    surface that does.
# Run as: cmake -DFRDAC=<exe> -DOUT=<dir> -P hardening.cmake
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")

execute_process(COMMAND "${FRDAC}" camera --time nan --triangles 2000 --out "${OUT}/cloud.ply"
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(rc EQUAL 0 OR EXISTS "${OUT}/cloud.ply")
  message(FATAL_ERROR "camera --time nan: rc ${rc}, file written: the NaN time was not refused\n${stderr}")
endif()
if(NOT stderr MATCHES "--time: 'nan' is not a finite number")
  message(FATAL_ERROR "camera --time nan: no clear error:\n${stderr}")
endif()

execute_process(COMMAND "${FRDAC}" phantom --triangles 2000 --out "${OUT}/mesh.ply" RESULT_VARIABLE rc ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "phantom failed (${rc}):\n${stderr}")
endif()
file(SHA256 "${OUT}/mesh.ply" before)
get_filename_component(out_name "${OUT}" NAME)  # the same file through another spelling of its path
execute_process(COMMAND "${FRDAC}" bench proximity --mesh "${OUT}/mesh.ply" --trace "${OUT}/../${out_name}/mesh.ply" --frames 1
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
file(SHA256 "${OUT}/mesh.ply" after)
if(rc EQUAL 0 OR NOT before STREQUAL after)
  message(FATAL_ERROR "bench proximity --mesh M --trace M: rc ${rc}, mesh changed: ${before} -> ${after}\n${stderr}")
endif()
if(NOT stderr MATCHES "refusing to overwrite the input")
  message(FATAL_ERROR "bench proximity --mesh M --trace M: no clear error:\n${stderr}")
endif()

# Values the simulator cannot run (width_px: 100000, haptic_rate_hz: 1e9) are refused by the validation.
foreach(bad "camera: {width_px: 100000}" "loop: {haptic_rate_hz: 1e9}")
  file(WRITE "${OUT}/range.yaml" "${bad}\n")
  execute_process(COMMAND "${FRDAC}" config --config "${OUT}/range.yaml" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
  if(rc EQUAL 0 OR NOT stderr MATCHES "must be in \\[")
    message(FATAL_ERROR "'${bad}' passed validation (rc ${rc})\n${stderr}")
  endif()
endforeach()
# (A study whose runs fail exits 1 with the failures listed in summary.json: tests/cli/full_disk.cmake.)

# --- never mixed: a non-empty --out needs --force, and --force clears the old runs
file(WRITE "${OUT}/tiny.yaml" "phantom: {triangles: 20000}\ntimeout_s: 2\n")
set(tiny --config "${OUT}/tiny.yaml" --scenario dynamic-fast --method ours --jobs 1 --no-report)
execute_process(COMMAND "${FRDAC}" experiment ${tiny} --runs 2 --out "${OUT}/mix" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR NOT EXISTS "${OUT}/mix/runs/dynamic-fast/ours/run2.csv")
  message(FATAL_ERROR "the first tiny study failed (${rc}):\n${stderr}")
endif()
file(SHA256 "${OUT}/mix/config.yaml" config_before)
file(SHA256 "${OUT}/mix/summary.json" summary_before)
execute_process(COMMAND "${FRDAC}" experiment ${tiny} --runs 1 --out "${OUT}/mix" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
file(SHA256 "${OUT}/mix/config.yaml" config_after)
file(SHA256 "${OUT}/mix/summary.json" summary_after)
if(rc EQUAL 0 OR NOT stderr MATCHES "is not empty" OR NOT config_before STREQUAL config_after OR NOT summary_before STREQUAL summary_after)
  message(FATAL_ERROR "a re-run into a non-empty --out without --force: rc ${rc}, files changed or no clear error:\n${stderr}")
endif()
file(WRITE "${OUT}/mix/my-notes.txt" "a user's file beside the study")
execute_process(COMMAND "${FRDAC}" experiment ${tiny} --runs 1 --force --out "${OUT}/mix" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR EXISTS "${OUT}/mix/runs/dynamic-fast/ours/run2.csv" OR NOT EXISTS "${OUT}/mix/runs/dynamic-fast/ours/run1.csv")
  message(FATAL_ERROR "--force did not replace the old runs (rc ${rc}): run2.csv of the old study is still there\n${stderr}")
endif()
if(NOT EXISTS "${OUT}/mix/my-notes.txt")
  message(FATAL_ERROR "--force removed a file that no study writes")
endif()
file(MAKE_DIRECTORY "${OUT}/project")
file(WRITE "${OUT}/project/config.yaml" "a config.yaml of something else\n")
execute_process(COMMAND "${FRDAC}" experiment ${tiny} --runs 1 --force --out "${OUT}/project" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT EXISTS "${OUT}/project/config.yaml")
  message(FATAL_ERROR "--force on a directory with only a config.yaml: rc ${rc} (config.yaml alone is no study)\n${stderr}")
endif()
file(MAKE_DIRECTORY "${OUT}/notastudy")
file(WRITE "${OUT}/notastudy/precious.txt" "keep me")
execute_process(COMMAND "${FRDAC}" experiment ${tiny} --runs 1 --force --out "${OUT}/notastudy" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT EXISTS "${OUT}/notastudy/precious.txt" OR NOT stderr MATCHES "holds no study")
  message(FATAL_ERROR "--force on a directory that holds no study: rc ${rc}, or it was cleared:\n${stderr}")
endif()

# --- no shell: an --out with a quote and ';' is a path for the report, never a command
find_program(PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PYTHON3)
  set(evil "${OUT}/x'; touch INJECTED; echo '")
  execute_process(COMMAND "${FRDAC}" experiment --config "${OUT}/tiny.yaml" --scenario dynamic-fast --method ours --runs 1
                          --jobs 1 --out "${evil}"
                  WORKING_DIRECTORY "${OUT}" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
  if(EXISTS "${OUT}/INJECTED")
    message(FATAL_ERROR "the --out path was run as a shell command (INJECTED exists)")
  endif()
  if(NOT rc EQUAL 0 OR NOT EXISTS "${evil}/index.html")
    message(FATAL_ERROR "a study into a directory named with a quote failed (rc ${rc}) or has no report:\n${stderr}")
  endif()
endif()

# --- numeric options: checked in their real type and range
foreach(args "phantom;--seed;-1;--out;${OUT}/x.ply" "bench;control;--passivity-runs;0" "bench;control;--passivity-runs;-1"
             "bench;proximity;--triangles;0" "bench;registration;--noise-scale;-1" "experiment;--timeout;nan"
             "deformation;--level;slow;--amplitude;nan" "phantom;--time;-7;--out;${OUT}/x.ply" "calibrate;--pairs;2e9"
             "calibrate;--pairs;2000000000" "experiment;--seed;-1" "camera;--width;100000;--out;${OUT}/c.ply")
  execute_process(COMMAND "${FRDAC}" ${args} RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
  if(NOT rc EQUAL 2 OR NOT stderr MATCHES "(is not|is outside|out of range)")
    message(FATAL_ERROR "'${args}': rc ${rc} (expected 2, refused as a bad argument):\n${stderr}")
  endif()
endforeach()
if(EXISTS "${OUT}/x.ply" OR EXISTS "${OUT}/c.ply")
  message(FATAL_ERROR "a refused command wrote its output")
endif()

# --- special files and duplicate keys
file(MAKE_DIRECTORY "${OUT}/adir")
execute_process(COMMAND "${FRDAC}" config --config "${OUT}/adir" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT stderr MATCHES "is a directory")
  message(FATAL_ERROR "config --config <a directory>: rc ${rc}\n${stderr}")
endif()
file(REMOVE "${OUT}/fifo.yaml" "${OUT}/fifo.ply")
execute_process(COMMAND mkfifo "${OUT}/fifo.yaml" "${OUT}/fifo.ply" RESULT_VARIABLE mk)
if(mk EQUAL 0)
  execute_process(COMMAND "${FRDAC}" config --config "${OUT}/fifo.yaml" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET TIMEOUT 20)
  if(rc EQUAL 0 OR NOT stderr MATCHES "is a FIFO")
    message(FATAL_ERROR "config --config <a FIFO>: rc ${rc} (a hang shows as a timeout)\n${stderr}")
  endif()
  execute_process(COMMAND "${FRDAC}" bench proximity --mesh "${OUT}/fifo.ply" --frames 1 RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET TIMEOUT 20)
  if(rc EQUAL 0 OR NOT stderr MATCHES "is a FIFO")
    message(FATAL_ERROR "bench proximity --mesh <a FIFO>: rc ${rc}\n${stderr}")
  endif()
endif()
file(CREATE_LINK /dev/urandom "${OUT}/random.ply" SYMBOLIC)
execute_process(COMMAND "${FRDAC}" bench proximity --mesh "${OUT}/random.ply" --frames 1 RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET TIMEOUT 20)
if(rc EQUAL 0 OR NOT stderr MATCHES "is a character device")
  message(FATAL_ERROR "bench proximity --mesh /dev/urandom: rc ${rc}\n${stderr}")
endif()
file(WRITE "${OUT}/dup.yaml" "seed: 3\nours: {d_safe_m: 0.01}\nseed: 4\n")
execute_process(COMMAND "${FRDAC}" config --config "${OUT}/dup.yaml" RESULT_VARIABLE rc ERROR_VARIABLE stderr OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT stderr MATCHES "dup.yaml:3: key 'seed' is given twice \\(first at line 1\\)")
  message(FATAL_ERROR "a duplicate YAML key: rc ${rc}\n${stderr}")
endif()

# --- phantom: the super fast peak of anatomy seed 1 (the anatomy whose inner arch folds without the
# fold guard, docs/phantom.md) does not intersect itself, and "watertight" means closed, manifold and
# free of self-intersections, so it is never claimed for a surface that passes through itself.
execute_process(COMMAND "${FRDAC}" phantom --seed 1 --level super-fast --time 0.25 RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
string(JSON si GET "${stdout}" self_intersections)
string(JSON wt GET "${stdout}" watertight)
string(JSON cm GET "${stdout}" closed_manifold)
if(NOT rc EQUAL 0 OR NOT si EQUAL 0 OR NOT wt OR NOT cm)
  message(FATAL_ERROR "phantom: self_intersections ${si}, watertight ${wt}, closed_manifold ${cm} (rc ${rc})")
endif()

message(STATUS "hardening: ok")
