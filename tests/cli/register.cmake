# CTest script: `frdac register` on files.
#  - correspondence mode on a file against itself gives the identity with every pair an inlier, and
#    --out holds the same JSON object as stdout;
#  - feature mode registers the phantom mesh to a simulated camera frame of it (the mesh-to-cloud
#    case of the study), with the fitness and the interface's keys;
#  - `frdac bench registration --source/--target` on the same pair: ours and Open3D's baselines;
#  - bad input gets a clear message and exit 1 (2 for a bad option), and --out is not written:
#    a missing file, a directory, too few points, a degenerate (coincident) cloud, correspondences
#    without --noise-bound or with different counts, an unknown unit, a NaN option.
# Run as: cmake -DFRDAC=<exe> -DOUT=<dir> -P register.cmake
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")

function(run_ok name)
  execute_process(COMMAND "${FRDAC}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE so ERROR_VARIABLE se)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}: exit ${rc}\n${se}")
  endif()
  set(stdout "${so}" PARENT_SCOPE)
  set(stderr "${se}" PARENT_SCOPE)
endfunction()

run_ok(phantom phantom --triangles 23996 --out "${OUT}/mesh.ply")
run_ok(camera camera --triangles 23996 --level slow --time 0.3 --seed 2 --out "${OUT}/frame.ply")

# --- correspondence mode: a file against itself
run_ok(self register --source "${OUT}/mesh.ply" --target "${OUT}/mesh.ply" --correspondences --noise-bound 0.001
       --out "${OUT}/self.json")
string(JSON ok GET "${stdout}" ok)
string(JSON inliers GET "${stdout}" inliers)
string(JSON n GET "${stdout}" correspondences)
string(JSON s GET "${stdout}" scale)
string(JSON t0 GET "${stdout}" translation_m 0)
string(JSON mode GET "${stdout}" parameters mode)
if(NOT ok STREQUAL "ON" OR NOT inliers EQUAL n OR NOT n EQUAL 12000 OR NOT mode STREQUAL "correspondences")
  message(FATAL_ERROR "self-registration: ok ${ok}, ${inliers} of ${n} inliers, mode ${mode}\n${stdout}")
endif()
if(s LESS 0.999999 OR s GREATER 1.000001 OR t0 LESS -1e-6 OR t0 GREATER 1e-6)
  message(FATAL_ERROR "self-registration is not the identity: scale ${s}, t_x ${t0}")
endif()
file(READ "${OUT}/self.json" saved)
string(JSON saved_inliers GET "${saved}" inliers)
string(JSON saved_T GET "${saved}" T_target_source)
string(JSON out_T GET "${stdout}" T_target_source)
if(NOT saved_inliers EQUAL inliers OR NOT saved_T STREQUAL out_T)
  message(FATAL_ERROR "--out differs from stdout")
endif()

# --- feature mode: the phantom mesh to a simulated camera frame (camera at the frame's origin)
run_ok(frame register --source "${OUT}/mesh.ply" --target "${OUT}/frame.ply" --voxel 0.006)
foreach(key T_target_source scale rotation_quat_wxyz translation_m correspondences inliers max_clique fitness rmse_m
            timing_ms parameters)
  string(JSON type ERROR_VARIABLE err TYPE "${stdout}" ${key})
  if(err)
    message(FATAL_ERROR "register: no '${key}' in the JSON:\n${stdout}")
  endif()
endforeach()
foreach(key normals fpfh matching solve refine)
  string(JSON v ERROR_VARIABLE err GET "${stdout}" timing_ms ${key})
  if(err)
    message(FATAL_ERROR "register: no timing_ms.${key}")
  endif()
endforeach()
string(JSON fitness GET "${stdout}" fitness)
string(JSON inliers GET "${stdout}" inliers)
if(fitness LESS 0.3 OR inliers LESS 6)
  message(FATAL_ERROR "phantom to its camera frame: fitness ${fitness}, ${inliers} inliers\n${stdout}")
endif()

# --- bad input: exit 1 (2 for a bad option value), a clear message, --out not written
file(WRITE "${OUT}/two.pcd" "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 0\n1 0 0\n")
set(same "")
foreach(i RANGE 99)
  string(APPEND same "0.5 0.5 0.5\n")
endforeach()
file(WRITE "${OUT}/same.pcd" "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\nDATA ascii\n${same}")
file(MAKE_DIRECTORY "${OUT}/dir.ply")
set(cases
  "1|no such file|--source,${OUT}/missing.ply,--target,${OUT}/mesh.ply"
  "1|directory|--source,${OUT}/dir.ply,--target,${OUT}/mesh.ply"
  "1|too few points|--source,${OUT}/two.pcd,--target,${OUT}/mesh.ply"
  "1|degenerate|--source,${OUT}/mesh.ply,--target,${OUT}/same.pcd"
  "1|needs --noise-bound|--source,${OUT}/mesh.ply,--target,${OUT}/mesh.ply,--correspondences"
  "1|as many target points|--source,${OUT}/mesh.ply,--target,${OUT}/frame.ply,--correspondences,--noise-bound,0.001"
  "1|unit|--source,${OUT}/mesh.ply,--target,${OUT}/mesh.ply,--units,furlong"
  "2|not a finite number|--source,${OUT}/mesh.ply,--target,${OUT}/mesh.ply,--voxel,nan")
foreach(c IN LISTS cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 want_rc)
  list(GET parts 1 want_msg)
  list(GET parts 2 args)
  string(REPLACE "," ";" args "${args}")
  file(REMOVE "${OUT}/bad.json")
  execute_process(COMMAND "${FRDAC}" register ${args} --out "${OUT}/bad.json" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE se)
  if(NOT rc EQUAL want_rc OR NOT se MATCHES "${want_msg}")
    message(FATAL_ERROR "register ${args}: exit ${rc} (want ${want_rc}), message:\n${se}\n(want '${want_msg}')")
  endif()
  if(EXISTS "${OUT}/bad.json" AND want_rc EQUAL 2)
    message(FATAL_ERROR "register ${args}: --out written although the options were refused")
  endif()
endforeach()
# --- the same pair as a bench: `frdac bench registration --source/--target`, ours and (when built)
# Open3D's RANSAC / FGR on the same clouds, features and pairs, each with fitness, RMSE and time
run_ok(bench bench registration --source "${OUT}/mesh.ply" --target "${OUT}/frame.ply" --voxel 0.006)
string(JSON kind GET "${stdout}" bench)
string(JSON ours_ok GET "${stdout}" methods frdac ok)
string(JSON ours_fit GET "${stdout}" methods frdac fitness)
string(JSON ours_ms GET "${stdout}" methods frdac comparable_ms)
string(JSON with_o3d GET "${stdout}" open3d)
if(NOT kind STREQUAL "registration-files" OR NOT ours_ok STREQUAL "ON" OR ours_fit LESS 0.3 OR NOT ours_ms GREATER 0)
  message(FATAL_ERROR "bench registration --source/--target: ${kind}, ours ok ${ours_ok}, fitness ${ours_fit}\n${stdout}")
endif()
if(with_o3d STREQUAL "ON")
  foreach(m open3d_ransac_features open3d_fgr_features open3d_ransac_correspondences)
    foreach(key ok solve_ms fitness rmse_m T_target_source rotation_to_ours_deg)
      string(JSON v ERROR_VARIABLE err GET "${stdout}" methods ${m} ${key})
      if(err)
        message(FATAL_ERROR "bench registration --source/--target: no methods.${m}.${key}\n${stdout}")
      endif()
    endforeach()
    string(JSON ms GET "${stdout}" methods ${m} solve_ms)
    if(NOT ms GREATER 0)
      message(FATAL_ERROR "bench registration: ${m} took ${ms} ms")
    endif()
  endforeach()
else()
  message(STATUS "no Open3D baselines in this build: only ours was checked")
endif()
execute_process(COMMAND "${FRDAC}" bench registration --source "${OUT}/missing.ply" --target "${OUT}/frame.ply"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE se)
if(NOT rc EQUAL 1 OR NOT se MATCHES "no such file")
  message(FATAL_ERROR "bench registration with a missing source: exit ${rc}\n${se}")
endif()
execute_process(COMMAND "${FRDAC}" bench registration --source "${OUT}/mesh.ply" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "bench registration --source without --target: exit ${rc} (want 2)")
endif()
message(STATUS "register: all checks passed")
