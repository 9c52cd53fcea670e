# CLI tests: fluidray-render on tiny fixtures (tests/data/io, plus inputs make_inputs.py writes at
# test time): good runs with their images checked, and every bad-input case of docs/CLI.md
# "Errors" with its exit status, its message and no output left behind. Label: cli.
if(NOT TARGET fluidray-render)
  return()
endif()

# Checks images independently of the renderer (also used by tests/integration).
add_executable(image_check image_check.cpp)
target_link_libraries(image_check PRIVATE fluidray_io nlohmann_json::nlohmann_json)
set_target_properties(image_check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# PendingOutputs (apps/fluidray-render/outputs.cpp), including the rollback of a commit whose
# rename fails halfway, which no run of the program can reach deterministically.
add_executable(cli_test_outputs test_outputs.cpp ${PROJECT_SOURCE_DIR}/apps/fluidray-render/outputs.cpp)
target_link_libraries(cli_test_outputs PRIVATE Catch2::Catch2 fluidray_cxx)
target_include_directories(cli_test_outputs PRIVATE ${PROJECT_SOURCE_DIR}/apps/fluidray-render)
set_target_properties(cli_test_outputs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
add_test(NAME cli_outputs COMMAND cli_test_outputs)
set_tests_properties(cli_outputs PROPERTIES LABELS cli TIMEOUT 60)

set(_bin $<TARGET_FILE:fluidray-render>)
set(_check $<TARGET_FILE:image_check>)
set(_d ${FLUIDRAY_TEST_DATA}/io)
set(_o ${CMAKE_CURRENT_BINARY_DIR}/out)
set(_g ${CMAKE_CURRENT_BINARY_DIR}/inputs) # written by make_inputs.py
set(_outs --out @OUT@/image.png --depth-out @OUT@/depth.exr --stats @OUT@/stats.json)

# cli_render(name W H MIN_FLUID ARGS...): exit 0, image.png of W x H with at least MIN_FLUID
# fluid pixels (about half the measured count, given beside each call), depth.exr and stats.json
# (expect_render.sh asks for all three and checks each).
function(cli_render name w h min)
  add_test(NAME cli_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_render.sh ${_bin} ${_check}
           ${_o}/${name} ${w} ${h} ${min} ${ARGN})
  set_tests_properties(cli_${name} PROPERTIES LABELS cli TIMEOUT 300 FIXTURES_REQUIRED cli_inputs)
endfunction()
# cli_error(name STATUS FRAGMENTS ARGS...): see expect_error.sh.
function(cli_error name status fragments)
  add_test(NAME cli_error_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.sh ${_bin}
           ${_o}/error_${name} ${status} ${fragments} ${ARGN})
  set_tests_properties(cli_error_${name} PROPERTIES LABELS cli TIMEOUT 120 FIXTURES_REQUIRED cli_inputs)
endfunction()

add_test(NAME cli_inputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_inputs.py ${_g})
set_tests_properties(cli_inputs PROPERTIES LABELS cli FIXTURES_SETUP cli_inputs)

# Good runs: the SPlisHSPlasH-like block (no h in the file), a CSV with h and colour mapping,
# a manual camera with every mode-independent option, shadows/AO/transparent with an OBJ.
cli_render(block_vtk 160 90 1200 ${_d}/block.vtk --particle-radius 0.008 --quiet) # 2548
cli_render(csv_h_colour 160 90 1000 ${_d}/block_h.csv --color-by TEMPERATURE --colormap coolwarm # 2007
           --range 20,27 --mode Shadows --quiet)
cli_render(manual_camera 120 120 2700 ${_d}/block.vtk --h 0.04 --eye 0.5,0.4,0.6 # 5434
           --target 0.1,0.1,0.1 --up 0,1,0 --fov 30 --threads 1 --color-by velocity)
cli_render(ao_obj 96 64 600 ${_d}/block.vtk --particle-radius 0.008 --mode ao --ao-samples 4 # 1284
           --obj ${_d}/quad.obj --quiet)
cli_render(transparent 96 64 covered:600 ${_d}/block.vtk --particle-radius 0.008 # 1260
           --mode transparent --colormap greyscale --color-by density --quiet)
cli_render(tolerance 96 64 600 ${_d}/block.vtk --particle-radius 0.008 --tolerance 1e-3 # 1284
           --quiet)
add_test(NAME cli_compare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_compare.sh ${_bin} ${_o}/compare
         ${_d}/block.vtk --particle-radius 0.008 --width 64 --height 36)
set_tests_properties(cli_compare PROPERTIES LABELS cli TIMEOUT 600)
# --help: status 0 and a line for every option SPEC "Offline command line" names.
set(_help_lines)
foreach(opt width height mode camera eye target up fov color-by colormap range reference out
            depth-out stats threads quiet h particle-radius)
  list(APPEND _help_lines --stdout "^ +--${opt} ")
endforeach()
add_test(NAME cli_help COMMAND bash ${PROJECT_SOURCE_DIR}/tests/integration/expect_run.sh 0
         ${_help_lines} -- ${_bin} --help)
set_tests_properties(cli_help PROPERTIES LABELS cli)

# Inputs nobody had tried (issue 7). A NaN or Inf in an attribute that is not colour-mapped
# is ignored: the image is the one of the block without it, bit for bit (measured identical).
# All particles at one point give the isolated kernel's small sphere. A block 1e7 from the
# origin with h = 1e-3 gives the image of the same block at the origin (the float model is
# relative to its origin): measured median 6.5e-6 h, p99 1.2e-5 h, max 2.0e-5 h, no mismatched
# pixel, PNGs differing by 1/255 in 1 pixel; bounds 10x that (at most 0.1 % mismatched,
# 2/255 in 10 pixels).
cli_render(nan_colour_unused 64 48 300 ${_g}/nan_colour.csv --quiet) # 615
cli_render(inf_colour_unused 64 48 300 ${_g}/inf_colour.csv --quiet) # 615
foreach(v nan inf)
  add_test(NAME cli_${v}_colour_unused_same COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_same_frame.sh
           ${_bin} ${_check} ${_o}/${v}_colour_unused_same ${_g}/${v}_colour.csv ${_g}/clean.csv
           0 0 0 0 0 0 --width 64 --height 48)
  set_tests_properties(cli_${v}_colour_unused_same PROPERTIES LABELS cli TIMEOUT 300
                       FIXTURES_REQUIRED cli_inputs)
endforeach()
cli_render(one_point 64 48 100 ${_g}/one_point.csv --color-by temperature --quiet) # 216
add_test(NAME cli_far_from_origin COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_same_frame.sh ${_bin}
         ${_check} ${_o}/far_from_origin ${_g}/far.csv ${_g}/near.csv 6.5e-5 1.2e-4 2e-4 1e-3 2 10
         --width 128 --height 96)
set_tests_properties(cli_far_from_origin PROPERTIES LABELS cli TIMEOUT 300 FIXTURES_REQUIRED cli_inputs)

# Bad input: the documented exit status (2 bad command line, 1 bad input or failure), one stderr
# line naming the problem, no output file.
cli_error(missing_file 1 "does_not_exist.vtk&file not found" ${_d}/does_not_exist.vtk --h 0.04 ${_outs})
cli_error(unknown_format 1 "points.xyz&unknown particle file format" ${_d}/points.xyz --h 0.04 ${_outs})
cli_error(nan_positions 1 "'position'&non-finite" ${_d}/bad_nan.vtk ${_outs})
cli_error(inf_positions 1 "'position'&non-finite&index 3" ${_g}/inf_position.csv ${_outs})
cli_error(nan_colour 1 "attribute&finite" ${_g}/nan_colour.csv --color-by temperature ${_outs})
cli_error(inf_colour 1 "attribute&finite" ${_g}/inf_colour.csv --color-by temperature ${_outs})
cli_error(h_zero_in_file 1 "'smoothing_length'&h = 0" ${_d}/bad_h_zero.csv ${_outs})
cli_error(h_negative_option 2 "--h must be a positive number, got -1" ${_d}/block.vtk --h -1 ${_outs})
cli_error(h_zero_option 2 "--h must be a positive number, got 0" ${_d}/block.vtk --h 0 ${_outs})
cli_error(radius_zero 2 "--particle-radius must be a positive number" ${_d}/block.vtk --particle-radius 0 ${_outs})
cli_error(h_and_radius 2 "either --h or --particle-radius" ${_d}/block.vtk --h 0.04 --particle-radius 0.008 ${_outs})
cli_error(no_h 1 "no smoothing length array&--h" ${_d}/block.vtk ${_outs})
cli_error(mismatched_field 1 "mismatched array lengths&'density'" ${_d}/bad_mismatch_field.vtk --h 0.04 ${_outs})
cli_error(mismatched_point_data 1 "mismatched array lengths&POINT_DATA" ${_d}/bad_mismatch_pointdata.vtk --h 0.04 ${_outs})
cli_error(mismatched_csv_row 1 "mismatched array lengths&line 3" ${_d}/bad_row.csv ${_outs})
cli_error(truncated_binary 1 "truncated binary data in POINTS" ${_d}/bad_truncated_points.vtk --h 0.04 ${_outs})
cli_error(malformed_header 1 "malformed header" ${_d}/bad_header.vtk --h 0.04 ${_outs})
cli_error(empty_frame 1 "empty frame&no particles" ${_d}/empty.vtk --h 0.04 ${_outs})
cli_error(empty_csv 1 "empty frame&no particles" ${_d}/empty.csv ${_outs})
cli_error(empty_ply 1 "empty frame&no particles" ${_g}/empty.ply --h 0.04 ${_outs})
cli_error(unknown_color_by 1 "unknown --color-by 'nope'&velocity, id, density" ${_d}/block.vtk --h 0.04 --color-by nope ${_outs})
cli_error(bad_mode 2 "--mode must be&'foo'" ${_d}/block.vtk --h 0.04 --mode foo ${_outs})
cli_error(bad_tolerance 2 "--tolerance must be a finite number >= 0" ${_d}/block.vtk --h 0.04 --tolerance -1 ${_outs})
cli_error(bad_width 2 "--width and --height must be 1 to 32768&0x1080" ${_d}/block.vtk --h 0.04 --width 0 ${_outs})
cli_error(bad_height 2 "--height = abc" ${_d}/block.vtk --h 0.04 --height abc ${_outs})
cli_error(bad_eye 2 "--eye expects x,y,z&'1,2'" ${_d}/block.vtk --h 0.04 --eye 1,2 ${_outs})
cli_error(nan_eye 2 "--eye expects x,y,z&'nan,0,1'" ${_d}/block.vtk --h 0.04 --eye nan,0,1 ${_outs})
cli_error(target_without_eye 2 "--target and --up need --eye" ${_d}/block.vtk --h 0.04 --target 0,0,0 ${_outs})
cli_error(bad_fov 2 "--fov must be between 0 and 180 degrees, got 200" ${_d}/block.vtk --h 0.04 --eye 1,1,1 --fov 200 ${_outs})
cli_error(bad_range 2 "--range a,b needs a < b" ${_d}/block.vtk --h 0.04 --color-by density --range 2,1 ${_outs})
cli_error(bad_colormap 2 "--colormap must be&'jet'" ${_d}/block.vtk --h 0.04 --colormap jet ${_outs})
cli_error(bad_camera 2 "--camera accepts only 'auto'&'orbit'" ${_d}/block.vtk --h 0.04 --camera orbit ${_outs})
cli_error(bad_threads 2 "--threads must be 0 to 4096, got -2" ${_d}/block.vtk --h 0.04 --threads -2 ${_outs})
cli_error(unknown_option 2 "--frobnicate" ${_d}/block.vtk --h 0.04 --frobnicate ${_outs})
cli_error(no_input 2 "INPUT is required" ${_outs})
cli_error(output_is_input 2 "would overwrite the input" ${_d}/block.vtk --h 0.04 --stats ${_d}/block.vtk)
cli_error(same_outputs 2 "must name different files" ${_d}/block.vtk --h 0.04 --out @OUT@/a.png --stats @OUT@/a.png)
cli_error(depth_not_float 2 "--depth-out needs a float image format&depth.png" ${_d}/block.vtk --h 0.04 --out @OUT@/image.png --depth-out @OUT@/depth.png)
cli_error(out_folder_missing 1 "no/such/folder&does not exist" ${_d}/block.vtk --h 0.04 --out @OUT@/no/such/folder/image.png)
cli_error(out_unknown_extension 1 "no image writer for the extension '.xyz'" ${_d}/block.vtk --h 0.04 --out @OUT@/image.xyz)
cli_error(out_is_directory 1 "is a directory" ${_d}/block.vtk --h 0.04 --out ${_d} --stats @OUT@/stats.json)
cli_error(stats_is_directory 1 "is a directory" ${_d}/block.vtk --h 0.04 --out @OUT@/image.png
          --depth-out @OUT@/depth.exr --stats ${CMAKE_CURRENT_BINARY_DIR})
cli_error(bad_obj 1 "bad_index.obj&out of range" ${_d}/block.vtk --h 0.04 --obj ${_d}/bad_index.obj ${_outs})
cli_error(compare_no_h_avg 2 "give --h-avg X or --stats" compare ${_d}/a.exr ${_d}/b.exr)

# Outputs that pass every check but cannot be written. A folder that takes no new file (/proc,
# even for root) is found when the outputs are staged, before the render. A write that fails
# late (a file size limit, as a full disk would) comes after the image was written: the run
# must still exit 1 naming the output and leave neither the image nor the depth behind.
cli_error(stats_unwritable 1 "/proc/stats.json&cannot create a file" ${_d}/block.vtk --h 0.04
          --out @OUT@/image.png --depth-out @OUT@/depth.exr --stats /proc/stats.json --quiet)
cli_error(depth_unwritable 1 "/proc/depth.exr&cannot create a file" ${_d}/block.vtk --h 0.04
          --out @OUT@/image.png --depth-out /proc/depth.exr --stats @OUT@/stats.json --quiet)
# 8x8: image.png 196 bytes, depth.exr 454 bytes, stats.json 1447 bytes; the limit is 1 KiB.
cli_error(stats_write_fails_late 1 "--stats&stats.json&cannot write" ${_d}/block.vtk --h 0.04
          --width 8 --height 8 ${_outs} --quiet)
set_tests_properties(cli_error_stats_write_fails_late PROPERTIES ENVIRONMENT FSIZE_LIMIT_KB=1)
# 200x200: image.png 14.9 KB, depth.exr 53 KB; the limit is 30 KiB.
cli_error(depth_write_fails_late 1 "--depth-out&depth.exr&cannot write" ${_d}/block.vtk --h 0.04
          --width 200 --height 200 ${_outs} --quiet)
set_tests_properties(cli_error_depth_write_fails_late PROPERTIES ENVIRONMENT FSIZE_LIMIT_KB=30)

# fluidray-generate --scene: a paper scene at a small count renders with about the asked count
# and a thick boundary; an unknown scene is refused and writes nothing.
if(TARGET fluidray-generate)
  add_test(NAME cli_generate_scene COMMAND bash -c "set -e; rm -rf \"$2\"; mkdir -p \"$2\"
\"$0\" --scene doubledambreak --particles 20000 --seed 3 --out \"$2/ddb.vtk\"
\"$1\" \"$2/ddb.vtk\" --width 96 --height 54 --mode shadows --color-by speed \
    --out \"$2/ddb.png\" --stats \"$2/stats.json\" --quiet
python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); n = s[\"particles\"]; \
t = s[\"thick_particles\"]; print(n, t); sys.exit(not (18000 <= n <= 22000 and 0 < t < n))' \"$2/stats.json\"
if \"$0\" --scene sponza --out \"$2/bad.vtk\"; then exit 1; fi
test ! -e \"$2/bad.vtk\""
           $<TARGET_FILE:fluidray-generate> ${_bin} ${_o}/generate_scene)
  set_tests_properties(cli_generate_scene PROPERTIES LABELS cli TIMEOUT 120)
endif()
