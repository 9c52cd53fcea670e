# Integration tests (label integration): the mock SPH solver under mpirun, rendering in situ
# through the C ABI. Frames of 1, 2 and 3 ranks must match (the solver's physics is bitwise
# rank-count independent, see apps/fluidray-mock-solver/README.md), fluidray must not touch the
# solver's memory (--checksum), the solver's neighbour lists must give the image fluidray's own
# search gives, the stub backend must work without Embree, and a failing render must not stop
# the solver; the live service (live/test_live.py) serves clients that watch, stall, steer and
# command the solver. Label asan: a 200-step run whose resident set must not grow (sanitizer builds).
# Every run goes through expect_run.sh: the exact exit status, the solver's `done` line with its
# visualisation failure count (the solver exits 0 when rendering fails, by design), and the
# frames themselves (image_check: each expected PNG, its size, fluid pixels, a stats.jsonl line
# per visualised step).
if(NOT TARGET fluidray-mock-solver)
  return()
endif()

add_executable(mock_compare mock_compare.cpp)
target_link_libraries(mock_compare PRIVATE fluidray_io)
set_target_properties(mock_compare PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

set(_out ${CMAKE_CURRENT_BINARY_DIR}/mock)
# Small and quick: ~3400 particles (1600 refined), frames at steps 0, 20, 40, 160x90.
set(_small_any --particles 4000 --steps 40 --every 20 --width 160 --height 90 --quiet)
set(_small ${_small_any} --threads 1)
set(_mpirun ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS})
set(_expect bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_run.sh)
# A run of _small that rendered every frame: status 0, no failure counted or printed.
set(_ran_small --stdout "done, 40 steps.*, 0 visualisation failure" --no-stderr "failed|error")
# Its frames: steps 0, 20, 40 at 160x90 with at least 700 fluid pixels (measured 1382-1385).
function(small_frames var dir)
  set(${var} --frames $<TARGET_FILE:image_check> ${dir} 160 90 700 0,20,40 PARENT_SCOPE)
endfunction()

function(mock_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "PROPERTIES;REQUIRES" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
  if(T_REQUIRES)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${T_REQUIRES}")
  endif()
endfunction()

# Clears the output folders first, so a stale frame never passes a comparison.
add_test(NAME integration.mock.clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${_out})
mock_test(integration.mock.clean PROPERTIES FIXTURES_SETUP mock_clean)

if(TARGET fluidray)
  # The default ghost layer: the solver's own reach (2 h), each ghost's owner passed.
  set(_layer_default "ghost layer 0.16 m = 1.28 h_vis \\(the solver's interaction reach\\).*fluidray_ghost_width_needed 0.375 m = 3 h_vis; ghost owners passed")
  foreach(np 1 2 3)
    small_frames(_frames ${_out}/np${np})
    add_test(NAME integration.mock.np${np}
      COMMAND ${_expect} 0 ${_ran_small} --stdout "${_layer_default}" ${_frames} -- ${_mpirun} -np ${np}
              $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum --out ${_out}/np${np})
    mock_test(integration.mock.np${np} PROPERTIES FIXTURES_SETUP mock_np${np} REQUIRES mock_clean)
  endforeach()
  foreach(np 2 3)
    # Images pixel for pixel (tolerance 0; measured 0 channels differing) and the same solver
    # state checksums as one rank. These small frames take the rank-0 path (auto); the halo
    # path of the same runs is integration.ghosts.default_np{2,3} below (--distribution halo).
    add_test(NAME integration.mock.ranks_np${np}_vs_np1
      COMMAND mock_compare ${_out}/np1 ${_out}/np${np} 0 3)
    mock_test(integration.mock.ranks_np${np}_vs_np1 REQUIRES mock_np1 mock_np${np})
  endforeach()

  # Neither thread count nor list skin (rebuild every step) may change the state or the image.
  small_frames(_frames ${_out}/np2_threads_skin)
  add_test(NAME integration.mock.threads_skin
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} -- ${_mpirun} -np 2
            $<TARGET_FILE:fluidray-mock-solver> ${_small_any} --checksum --threads 2 --skin 0
            --out ${_out}/np2_threads_skin)
  mock_test(integration.mock.threads_skin PROPERTIES FIXTURES_SETUP mock_ts REQUIRES mock_clean)
  add_test(NAME integration.mock.threads_skin_vs_np1
    COMMAND mock_compare ${_out}/np1 ${_out}/np2_threads_skin 0 3)
  mock_test(integration.mock.threads_skin_vs_np1 REQUIRES mock_np1 mock_ts)
  # The same on the halo path (auto sends frames this small to rank 0).
  small_frames(_frames ${_out}/np2_threads_skin_halo)
  add_test(NAME integration.mock.threads_skin_halo
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} --stats ${_out}/np2_threads_skin_halo
            "\"distribution\":\"halo\"" -- ${_mpirun} -np 2
            $<TARGET_FILE:fluidray-mock-solver> ${_small_any} --checksum --threads 2 --skin 0
            --distribution halo --out ${_out}/np2_threads_skin_halo)
  mock_test(integration.mock.threads_skin_halo PROPERTIES FIXTURES_SETUP mock_tsh REQUIRES mock_clean)
  add_test(NAME integration.mock.threads_skin_halo_vs_np1
    COMMAND mock_compare ${_out}/np1 ${_out}/np2_threads_skin_halo 0 3)
  mock_test(integration.mock.threads_skin_halo_vs_np1 REQUIRES mock_np1 mock_tsh)

  # fluidray's own neighbour search must give the image the solver's lists give. At one rank,
  # where fluidray uses the lists (with ghosts it builds its own halo and searches itself), and
  # the stats must say the lists were used.
  small_frames(_frames ${_out}/np1_no_neighbours)
  add_test(NAME integration.mock.no_neighbours
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} -- ${_mpirun} -np 1
            $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum --no-neighbours
            --out ${_out}/np1_no_neighbours)
  mock_test(integration.mock.no_neighbours PROPERTIES FIXTURES_SETUP mock_nonb REQUIRES mock_clean)
  add_test(NAME integration.mock.no_neighbours_vs_lists
    COMMAND mock_compare ${_out}/np1 ${_out}/np1_no_neighbours 0 3)
  mock_test(integration.mock.no_neighbours_vs_lists REQUIRES mock_np1 mock_nonb)
  # And without lists on the halo path, 2 ranks (one rank has no halo path).
  small_frames(_frames ${_out}/np2_no_neighbours_halo)
  add_test(NAME integration.mock.no_neighbours_halo
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} --stats ${_out}/np2_no_neighbours_halo
            "\"distribution\":\"halo\"" -- ${_mpirun} -np 2
            $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum --no-neighbours
            --distribution halo --out ${_out}/np2_no_neighbours_halo)
  mock_test(integration.mock.no_neighbours_halo PROPERTIES FIXTURES_SETUP mock_nonbh REQUIRES mock_clean)
  add_test(NAME integration.mock.no_neighbours_halo_vs_lists
    COMMAND mock_compare ${_out}/np1 ${_out}/np2_no_neighbours_halo 0 3)
  mock_test(integration.mock.no_neighbours_halo_vs_lists REQUIRES mock_np1 mock_nonbh)
  add_test(NAME integration.mock.lists_used
    COMMAND sh -c "grep -q '\"neighbours_from_solver\":true' '${_out}/np1/stats.jsonl' && grep -q '\"neighbours_from_solver\":false' '${_out}/np1_no_neighbours/stats.jsonl'")
  mock_test(integration.mock.lists_used REQUIRES mock_np1 mock_nonb)

  # The solver's ghosts and lists as a solver keeps them (issue 9; docs/ABI.md, "Ghosts and
  # neighbour lists"). The default runs above pass each ghost's owner rank and index and the
  # ghost layer (the solver's own 2 h reach, narrower than the 3 h fluidray needs). Below, with
  # --distribution halo (fluidray's auto preprocesses a frame this small at rank 0, where no
  # ghost matters), each variant runs at 1, 2 and 3 ranks and must give the single-rank frames
  # pixel for pixel (tolerance 0; measured 0 channels differing) and the same solver state: the
  # default ghosts, --ghost-width auto (as wide as fluidray_ghost_width_needed asks),
  # --half-lists (each pair once), --ghost-ids none (fluidray's own halo), --ghost-ids global
  # (each particle's global id instead of the owners: resolved in the halo exchange) against
  # the default one-rank run, --periodic z (the fluid wraps around in z; its ghosts hold periodic
  # images, the face stays closed), also with global ids, against its own one-rank run. Each run ~3-5 s on the loaded 2-core
  # machine.
  # At 2 and 3 ranks every stats line must also say where the halo came from (measured at
  # 3400 particles, 3 ranks: own halo 422 kB of particles sent; the solver's 2 h ghosts 1323 of
  # 2223 halo copies, 134 kB topped up; auto: all 2223, no particle sent).
  set(_halo "\"distribution\":\"halo\"")
  set(_solver_rows "\"solver_rows\":true")
  set(_ghost_variants default auto own_halo half_lists periodic ids periodic_ids)
  set(_ghost_log_default "${_layer_default}")
  set(_ghost_stats_default ${_halo} ${_solver_rows})
  set(_ghost_stats_auto ${_halo} ${_solver_rows} "\"bytes\":{\"particles\":0,")
  set(_ghost_stats_own_halo ${_halo} "\"solver_ghosts\":0,\"solver_rows\":false")
  set(_ghost_stats_half_lists ${_halo} ${_solver_rows})
  set(_ghost_stats_periodic ${_halo} ${_solver_rows})
  set(_ghost_args_auto --ghost-width auto)
  set(_ghost_log_auto "ghost layer 0.375 m = 3 h_vis \\(as fluidray asks, --ghost-width auto\\)")
  set(_ghost_args_own_halo --ghost-ids none)
  set(_ghost_log_own_halo "no ghost owners \\(--ghost-ids none\\)")
  set(_ghost_ids_log "ghost global ids passed \\(particle_id\\)")
  set(_ghost_args_ids --ghost-ids global)
  set(_ghost_log_ids "${_ghost_ids_log}")
  set(_ghost_stats_ids ${_halo} ${_solver_rows})
  set(_ghost_args_periodic_ids --periodic z --ghost-ids global)
  set(_ghost_log_periodic_ids "${_ghost_ids_log}")
  set(_ghost_stats_periodic_ids ${_halo} ${_solver_rows})
  set(_ghost_args_half_lists --half-lists)
  set(_ghost_log_half_lists "${_layer_default}")
  set(_ghost_args_periodic --periodic z)
  set(_ghost_log_periodic "${_layer_default}")
  foreach(variant ${_ghost_variants})
    foreach(np 1 2 3)
      if(variant MATCHES "^(default|own_halo)$" AND np EQUAL 1)
        continue() # integration.mock.np1; no ghosts at one rank, so no halo of any kind
      endif()
      set(_dir ${_out}/ghosts_${variant}_np${np})
      small_frames(_frames ${_dir})
      set(_stats)
      if(np GREATER 1)
        foreach(text ${_ghost_stats_${variant}})
          list(APPEND _stats --stats ${_dir} ${text})
        endforeach()
      endif()
      add_test(NAME integration.ghosts.${variant}_np${np}
        COMMAND ${_expect} 0 ${_ran_small} --stdout "${_ghost_log_${variant}}" ${_frames}
                ${_stats} -- ${_mpirun} -np ${np} $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum
                --distribution halo ${_ghost_args_${variant}} --out ${_dir})
      mock_test(integration.ghosts.${variant}_np${np}
        PROPERTIES FIXTURES_SETUP ghosts_${variant}_np${np} REQUIRES mock_clean)
      if(variant MATCHES "^periodic")
        if(variant STREQUAL "periodic" AND np EQUAL 1)
          continue()
        endif()
        set(_base ${_out}/ghosts_periodic_np1)
        set(_base_fixture ghosts_periodic_np1)
      else()
        set(_base ${_out}/np1)
        set(_base_fixture mock_np1)
      endif()
      add_test(NAME integration.ghosts.${variant}_np${np}_vs_np1
        COMMAND mock_compare ${_base} ${_dir} 0 3)
      mock_test(integration.ghosts.${variant}_np${np}_vs_np1
        REQUIRES ${_base_fixture} ghosts_${variant}_np${np})
    endforeach()
  endforeach()
  # All at once: periodic images in a half list, ghosts as wide as fluidray asks, 3 ranks.
  set(_dir ${_out}/ghosts_periodic_half_auto_np3)
  small_frames(_frames ${_dir})
  set(_stats)
  foreach(text ${_ghost_stats_auto})
    list(APPEND _stats --stats ${_dir} ${text})
  endforeach()
  add_test(NAME integration.ghosts.periodic_half_auto_np3
    COMMAND ${_expect} 0 ${_ran_small} --stdout "${_ghost_log_auto}" ${_frames} ${_stats}
            -- ${_mpirun} -np 3 $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum
            --distribution halo --periodic z --half-lists --ghost-width auto --out ${_dir})
  mock_test(integration.ghosts.periodic_half_auto_np3
    PROPERTIES FIXTURES_SETUP ghosts_pha_np3 REQUIRES mock_clean)
  add_test(NAME integration.ghosts.periodic_half_auto_np3_vs_np1
    COMMAND mock_compare ${_out}/ghosts_periodic_np1 ${_dir} 0 3)
  mock_test(integration.ghosts.periodic_half_auto_np3_vs_np1
    REQUIRES ghosts_periodic_np1 ghosts_pha_np3)

  # Other modes and colour mapping run through the same path (frames written, memory untouched).
  small_frames(_frames ${_out}/np2_shadows)
  add_test(NAME integration.mock.shadows_pressure
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} -- ${_mpirun} -np 2
            $<TARGET_FILE:fluidray-mock-solver> ${_small} --checksum --mode shadows
            --color-by pressure --out ${_out}/np2_shadows)
  mock_test(integration.mock.shadows_pressure REQUIRES mock_clean)

  # The error-bounded mode through the ABI (config.tolerance): 2 ranks, the frames written, each
  # stats line naming the settings the tolerance chose (1e-3 h_avg: float, 4 bisections).
  small_frames(_frames ${_out}/np2_tolerance)
  add_test(NAME integration.mock.tolerance
    COMMAND ${_expect} 0 ${_ran_small} ${_frames} -- ${_mpirun} -np 2
            $<TARGET_FILE:fluidray-mock-solver> ${_small} --tolerance 1e-3 --out ${_out}/np2_tolerance)
  mock_test(integration.mock.tolerance REQUIRES mock_clean PROPERTIES FIXTURES_SETUP mock_tolerance)
  add_test(NAME integration.mock.tolerance_settings
    COMMAND sh -c "test $(grep -c '\"bisection_iterations\":4,\"offset_culling\":0.5,\"precise\":false' '${_out}/np2_tolerance/stats.jsonl') -eq 3")
  mock_test(integration.mock.tolerance_settings REQUIRES mock_tolerance)

  # A render that cannot write its output must not take the solver down: fluidray reports the
  # error on every visualised step, the solver counts all three and finishes its steps (exit
  # status 0, the done line printed), and no frame appears anywhere.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_a_folder "a file where the output folder should be\n")
  add_test(NAME integration.mock.render_failure_survived
    COMMAND ${_expect} 0 --stdout "done, 40 steps.*, 3 visualisation failure"
            --stderr "rank 0: fluidray_execute failed at step 0: .*not_a_folder/frames"
            --stderr "rank 1: fluidray_execute failed at step 40: "
            --no-frames ${CMAKE_CURRENT_BINARY_DIR}/not_a_folder/frames
            -- ${_mpirun} -np 2 $<TARGET_FILE:fluidray-mock-solver> ${_small}
            --out ${CMAKE_CURRENT_BINARY_DIR}/not_a_folder/frames)
  mock_test(integration.mock.render_failure_survived)

  # Longer and larger: the dam break stays finite and loses no particle for 300 steps.
  add_test(NAME integration.mock.stability
    COMMAND ${_expect} 0 --stdout "done, 300 steps.*, 0 visualisation failure" --no-stderr "broke down"
            -- ${_mpirun} -np 2 $<TARGET_FILE:fluidray-mock-solver> --particles 12000 --steps 300
            --every 100 --threads 1 --quiet)
  mock_test(integration.mock.stability TIMEOUT 600)
endif()

# The live service end to end (live/test_live.py, pytest): the solver serving while clients
# watch, stall, steer and command it; --async against the synchronous mode; CURVE; a port in
# use. One ctest test per pytest test, each with its own timeout (measured 3-25 s each).
if(TARGET fluidray AND TARGET fluidray-client)
  string(JOIN " " _mpirun_line ${_mpirun})
  foreach(case three_clients_steer_watch_stall stalled_client_does_not_slow_the_solver
          solver_commands async_blocks_less curve_keys port_in_use_is_a_clear_error)
    add_test(NAME integration.live.${case}
      COMMAND ${PROJECT_SOURCE_DIR}/.venv/bin/python -m pytest -q -s -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/live/test_live.py::test_${case})
    mock_test(integration.live.${case} TIMEOUT 180)
    set_tests_properties(integration.live.${case} PROPERTIES ENVIRONMENT
      "FLUIDRAY_MPIRUN=${_mpirun_line};FLUIDRAY_MOCK_SOLVER=$<TARGET_FILE:fluidray-mock-solver>;FLUIDRAY_CLIENT=$<TARGET_FILE:fluidray-client>")
  endforeach()
endif()

if(TARGET fluidray-mock-solver-stub)
  # The stub backend validates and records without Embree; the solver must run against it.
  # It renders nothing, so it must write no frame either.
  add_test(NAME integration.mock.stub
    COMMAND ${_expect} 0 ${_ran_small} --stdout "\\(stub\\): 3 frames processed"
            --no-frames ${_out}/stub
            -- ${_mpirun} -np 2 $<TARGET_FILE:fluidray-mock-solver-stub> ${_small} --checksum
            --out ${_out}/stub)
  mock_test(integration.mock.stub REQUIRES mock_clean)
endif()

# A bad command line: status 2 (not a crash, which mpirun reports differently) and one line
# naming the option, at one rank and at two.
foreach(np 1 2)
  add_test(NAME integration.mock.bad_mode_np${np}
    COMMAND ${_expect} 2 --stderr "^fluidray-mock-solver: error: --mode: bogus not in"
            -- ${_mpirun} -np ${np} $<TARGET_FILE:fluidray-mock-solver> --mode bogus)
  mock_test(integration.mock.bad_mode_np${np})
endforeach()
# Ghost and list options the solver cannot honour: status 2 and one line naming the problem.
add_test(NAME integration.ghosts.width_below_reach
  COMMAND ${_expect} 2 --stderr "^fluidray-mock-solver: error: --ghost-width 1 is narrower than the solver's interaction reach, 1.28 h_vis"
          -- ${_mpirun} -np 2 $<TARGET_FILE:fluidray-mock-solver> ${_small} --ghost-width 1)
mock_test(integration.ghosts.width_below_reach)
add_test(NAME integration.ghosts.half_lists_need_lists
  COMMAND ${_expect} 2 --stderr "^fluidray-mock-solver: error: --half-lists needs the lists"
          -- ${_mpirun} -np 1 $<TARGET_FILE:fluidray-mock-solver> --half-lists --no-neighbours)
mock_test(integration.ghosts.half_lists_need_lists)
# 64 particles: a tank 3 spacings deep, shallower than twice the lists' reach (6.9 spacings).
add_test(NAME integration.ghosts.periodic_too_shallow
  COMMAND ${_expect} 2 --stderr "^fluidray-mock-solver: error: --periodic z: the tank is .* m deep, it must be deeper than"
          -- ${_mpirun} -np 1 $<TARGET_FILE:fluidray-mock-solver> --particles 64 --steps 0 --periodic z)
mock_test(integration.ghosts.periodic_too_shallow)

# --serve-keys only means something with --serve.
add_test(NAME integration.mock.serve_keys_need_serve
  COMMAND ${_expect} 2 --stderr "^fluidray-mock-solver: error: --serve-keys needs --serve"
          -- ${_mpirun} -np 1 $<TARGET_FILE:fluidray-mock-solver> --serve-keys
          ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
mock_test(integration.mock.serve_keys_need_serve)
add_test(NAME integration.mock.help
  COMMAND ${_expect} 0 --stdout "^ +--particles " --stdout "^ +--every " --stdout "^ +--out "
          --stdout "^ +--serve " --stdout "^ +--async"
          -- ${_mpirun} -np 1 $<TARGET_FILE:fluidray-mock-solver> --help)
mock_test(integration.mock.help)

if(FLUIDRAY_SANITIZE AND TARGET fluidray)
  # 200 steps rendered every 20 under AddressSanitizer: no leak (LeakSanitizer at exit) and a
  # resident set that grows by at most 24 MiB after the 60-step warm-up (sampled every 20 steps
  # from /proc/self/statm by the solver itself). The quarantine is kept small so that freed
  # memory ASan holds back does not look like growth. OpenMPI unloads its plugins before the leak
  # check, which leaves their leaks unnamed: a preloaded no-op dlclose keeps them mapped so that
  # lsan_mpi.supp can suppress them by name (and nothing else).
  add_library(mock_nodlclose SHARED nodlclose.c)
  target_compile_options(mock_nodlclose PRIVATE -fno-sanitize=all)
  target_link_options(mock_nodlclose PRIVATE -fno-sanitize=all)
  add_test(NAME integration.mock.asan_long_run
    COMMAND ${_mpirun} -x LD_PRELOAD=$<TARGET_FILE:mock_nodlclose> -np 2
            $<TARGET_FILE:fluidray-mock-solver> --particles 4000 --steps 200
            --every 20 --width 160 --height 90 --threads 1 --checksum --rss-check --rss-margin 24
            --rss-warmup 60 --out ${_out}/asan)
  set_tests_properties(integration.mock.asan_long_run PROPERTIES LABELS "asan;integration" TIMEOUT 1800
    FIXTURES_REQUIRED mock_clean
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:quarantine_size_mb=16:abort_on_error=1:verify_asan_link_order=0;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_mpi.supp:print_suppressions=0:fast_unwind_on_malloc=0")
endif()
