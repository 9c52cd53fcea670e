# CLI tests: fluidray-render on tiny fixtures (tests/data/io), good runs and every bad-input
# case of SPEC "Offline command line". Label: cli.
if(NOT TARGET fluidray-render)
  return()
endif()
set(_bin $<TARGET_FILE:fluidray-render>)
set(_d ${FLUIDRAY_TEST_DATA}/io)
set(_o ${CMAKE_CURRENT_BINARY_DIR}/out)
set(_outs --out @OUT@/image.png --depth-out @OUT@/depth.exr --stats @OUT@/stats.json)

function(cli_render name)
  add_test(NAME cli_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_render.sh ${_bin} ${_o}/${name} ${ARGN})
  set_tests_properties(cli_${name} PROPERTIES LABELS cli TIMEOUT 300)
endfunction()
function(cli_error name)
  add_test(NAME cli_error_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.sh ${_bin} ${_o}/error_${name} ${ARGN})
  set_tests_properties(cli_error_${name} PROPERTIES LABELS cli TIMEOUT 120)
endfunction()

# Good runs: the SPlisHSPlasH-like block (no h in the file), a CSV with h and colour mapping,
# a manual camera with every mode-independent option, shadows/AO/transparent with an OBJ.
cli_render(block_vtk ${_d}/block.vtk --particle-radius 0.008 --width 160 --height 90 ${_outs} --quiet)
cli_render(csv_h_colour ${_d}/block_h.csv --width 160 --height 90 --color-by TEMPERATURE
           --colormap coolwarm --range 20,27 --mode Shadows ${_outs} --quiet)
cli_render(manual_camera ${_d}/block.vtk --h 0.04 --width 120 --height 120 --eye 0.5,0.4,0.6
           --target 0.1,0.1,0.1 --up 0,1,0 --fov 30 --threads 1 --color-by velocity ${_outs})
cli_render(ao_obj ${_d}/block.vtk --particle-radius 0.008 --width 96 --height 64 --mode ao
           --ao-samples 4 --obj ${_d}/quad.obj ${_outs} --quiet)
cli_render(transparent ${_d}/block.vtk --particle-radius 0.008 --width 96 --height 64
           --mode transparent --colormap greyscale --color-by density --out @OUT@/image.png --quiet)
add_test(NAME cli_compare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_compare.sh ${_bin} ${_o}/compare
         ${_d}/block.vtk --particle-radius 0.008 --width 64 --height 36)
set_tests_properties(cli_compare PROPERTIES LABELS cli TIMEOUT 600)
add_test(NAME cli_help COMMAND ${_bin} --help)
set_tests_properties(cli_help PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION
  "--width.*--height.*--mode.*--camera.*--eye.*--target.*--up.*--fov.*--color-by.*--colormap.*--range.*--reference.*--out.*--depth-out.*--stats.*--threads.*--quiet")

# Bad input: non-zero exit, one stderr line, no output file.
cli_error(missing_file ${_d}/does_not_exist.vtk --h 0.04 ${_outs})
cli_error(unknown_format ${_d}/points.xyz --h 0.04 ${_outs})
cli_error(nan_positions ${_d}/bad_nan.vtk ${_outs})
cli_error(h_zero_in_file ${_d}/bad_h_zero.csv ${_outs})
cli_error(h_negative_option ${_d}/block.vtk --h -1 ${_outs})
cli_error(h_zero_option ${_d}/block.vtk --h 0 ${_outs})
cli_error(radius_zero ${_d}/block.vtk --particle-radius 0 ${_outs})
cli_error(h_and_radius ${_d}/block.vtk --h 0.04 --particle-radius 0.008 ${_outs})
cli_error(no_h ${_d}/block.vtk ${_outs})
cli_error(mismatched_field ${_d}/bad_mismatch_field.vtk --h 0.04 ${_outs})
cli_error(mismatched_point_data ${_d}/bad_mismatch_pointdata.vtk --h 0.04 ${_outs})
cli_error(mismatched_csv_row ${_d}/bad_row.csv ${_outs})
cli_error(truncated_binary ${_d}/bad_truncated_points.vtk --h 0.04 ${_outs})
cli_error(malformed_header ${_d}/bad_header.vtk --h 0.04 ${_outs})
cli_error(empty_frame ${_d}/empty.vtk --h 0.04 ${_outs})
cli_error(empty_csv ${_d}/empty.csv ${_outs})
cli_error(unknown_color_by ${_d}/block.vtk --h 0.04 --color-by nope ${_outs})
cli_error(bad_mode ${_d}/block.vtk --h 0.04 --mode foo ${_outs})
cli_error(bad_width ${_d}/block.vtk --h 0.04 --width 0 ${_outs})
cli_error(bad_height ${_d}/block.vtk --h 0.04 --height abc ${_outs})
cli_error(bad_eye ${_d}/block.vtk --h 0.04 --eye 1,2 ${_outs})
cli_error(nan_eye ${_d}/block.vtk --h 0.04 --eye nan,0,1 ${_outs})
cli_error(target_without_eye ${_d}/block.vtk --h 0.04 --target 0,0,0 ${_outs})
cli_error(bad_fov ${_d}/block.vtk --h 0.04 --eye 1,1,1 --fov 200 ${_outs})
cli_error(bad_range ${_d}/block.vtk --h 0.04 --color-by density --range 2,1 ${_outs})
cli_error(bad_colormap ${_d}/block.vtk --h 0.04 --colormap jet ${_outs})
cli_error(bad_camera ${_d}/block.vtk --h 0.04 --camera orbit ${_outs})
cli_error(bad_threads ${_d}/block.vtk --h 0.04 --threads -2 ${_outs})
cli_error(unknown_option ${_d}/block.vtk --h 0.04 --frobnicate ${_outs})
cli_error(no_input ${_outs})
cli_error(out_folder_missing ${_d}/block.vtk --h 0.04 --out @OUT@/no/such/folder/image.png)
cli_error(out_unknown_extension ${_d}/block.vtk --h 0.04 --out @OUT@/image.xyz)
cli_error(depth_not_float ${_d}/block.vtk --h 0.04 --out @OUT@/image.png --depth-out @OUT@/depth.png)
cli_error(bad_obj ${_d}/block.vtk --h 0.04 --obj ${_d}/bad_index.obj ${_outs})
cli_error(compare_no_h_avg compare ${_d}/a.exr ${_d}/b.exr)
