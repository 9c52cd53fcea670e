! A Fortran solver's use of fluidray through the shipped iso_c_binding module: MPI_COMM_WORLD's
! handle, one frame from (3, n) arrays, the image fetched, a bad argument reported by name, the
! solver's ghosts (periodic images, by owner and by global id) and the ghost width query, the
! steering calls, and a context with a frame server (refused by the stub).
program fortran_frame
  use, intrinsic :: iso_c_binding
  use mpi
  use fluidray
  implicit none
  type(fluidray_config) :: cfg
  type(fluidray_frame) :: frame
  type(fluidray_info) :: info
  type(fluidray_command) :: command
  type(c_ptr) :: served
  character(kind=c_char), allocatable, target :: endpoint_chars(:)
  character(len=:), allocatable :: endpoint
  type(c_ptr) :: ctx, rgba
  real(c_double), allocatable, target :: x(:, :), v(:, :)
  integer(c_int32_t), allocatable, target :: owner(:), owner_index(:), periodic(:)
  integer(c_int64_t), allocatable, target :: ids(:)
  real(c_double) :: width
  integer(c_int32_t) :: w, h
  integer :: ierr, i, j, k, n, status, failures
  character(len=:), allocatable :: message

  failures = 0
  call MPI_Init(ierr)
  if (fluidray_abi_version() < 1) failures = failures + 1
  print '(a, a)', 'fluidray ', fluidray_version_string()

  status = fluidray_config_init(cfg)
  ! The module's init passes c_sizeof(cfg), which must be the C struct's size (ABI 2).
  if (cfg%struct_size /= 232 .or. c_associated(cfg%serve_endpoint) .or. cfg%async /= 0 .or. &
      cfg%distribution /= FLUIDRAY_DISTRIBUTION_AUTO) then
    print '(a, i0)', 'config struct_size ', cfg%struct_size
    failures = failures + 1
  end if
  cfg%comm = MPI_COMM_WORLD
  cfg%width = 48
  cfg%height = 32
  cfg%keep_image = 1
  status = fluidray_context_create(cfg, ctx)
  if (status /= FLUIDRAY_SUCCESS) then
    print '(a)', fluidray_get_last_error(c_null_ptr)
    stop 1
  end if

  ! A 10 x 6 x 6 block at spacing 0.4 h, moving sideways.
  allocate(x(3, 360), v(3, 360))
  n = 0
  do k = 0, 5
    do j = 0, 5
      do i = 0, 9
        n = n + 1
        x(:, n) = [0.4d0 * i, 0.4d0 * j, 0.4d0 * k]
        v(:, n) = [1d0, 0d0, 0d0]
      end do
    end do
  end do

  status = fluidray_frame_init(frame)
  if (frame%struct_size /= 336 .or. c_associated(frame%ghost_owner%data) .or. &
      frame%neighbour_half /= 0) then
    print '(a, i0)', 'frame struct_size ', frame%struct_size
    failures = failures + 1
  end if
  frame%step = 7
  frame%time = 0.7d0
  frame%solver_step_s = 0.01d0
  frame%owned_count = n
  frame%position = fluidray_view_f64(x(1, 1), 3)
  frame%velocity = fluidray_view_f64(v(1, 1), 3)
  frame%constant_h = 1d0
  status = fluidray_execute(ctx, frame)
  if (status /= FLUIDRAY_SUCCESS) then
    print '(a)', 'execute: ' // fluidray_get_last_error(ctx)
    failures = failures + 1
  end if

  status = fluidray_get_info(ctx, info)
  if (info%last_step /= 7 .or. info%last_owned /= n) failures = failures + 1
  if (info%is_stub == 0) then
    if (info%frames_rendered /= 1) failures = failures + 1
    status = fluidray_get_image(ctx, rgba, w, h)
    if (status /= FLUIDRAY_SUCCESS .or. w /= 48 .or. h /= 32 .or. .not. c_associated(rgba)) then
      print '(a)', 'get_image: ' // fluidray_get_last_error(ctx)
      failures = failures + 1
    end if
  end if

  ! A bad argument comes back as a status and a message naming it; the next call works.
  frame%owned_count = -1
  status = fluidray_execute(ctx, frame)
  message = fluidray_get_last_error(ctx)
  if (status /= FLUIDRAY_ERROR_INVALID_ARGUMENT .or. index(message, 'frame->owned_count') == 0) then
    print '(a, i0, a, a)', 'expected an invalid argument, got ', status, ': ', message
    failures = failures + 1
  end if
  ! fluidray_get_info says that the last frame failed.
  status = fluidray_get_info(ctx, info)
  if (info%last_status /= FLUIDRAY_ERROR_INVALID_ARGUMENT .or. info%frames_failed /= 1 .or. &
      info%struct_size /= 176 .or. info%last_failed_step /= 7 .or. info%last_failed_rank /= 0) then
    print '(a, i0, a, i0)', 'info after a failure: last_status ', info%last_status, &
      ', frames_failed ', info%frames_failed
    failures = failures + 1
  end if
  frame%owned_count = n
  status = fluidray_set_color_map(ctx, '', FLUIDRAY_COLORMAP_VIRIDIS, 0d0, 1d0, 1)
  if (status /= FLUIDRAY_SUCCESS) failures = failures + 1
  status = fluidray_execute(ctx, frame)
  if (status /= FLUIDRAY_SUCCESS) failures = failures + 1

  ! The solver's ghosts: the top layer as periodic images of this rank's own particles (left
  ! out by fluidray), then one of them not marked periodic, refused by name.
  allocate(owner(60), owner_index(60), periodic(60))
  owner = 0
  periodic = 1
  do i = 1, 60
    owner_index(i) = i - 1
  end do
  frame%owned_count = n - 60
  frame%ghost_count = 60
  frame%ghost_owner = fluidray_view_i32(owner(1), 1)
  frame%ghost_owner_index = fluidray_view_i32(owner_index(1), 1)
  frame%ghost_periodic = fluidray_view_i32(periodic(1), 1)
  frame%ghost_width = 3d0
  frame%step = 8
  status = fluidray_execute(ctx, frame)
  if (status /= FLUIDRAY_SUCCESS) then
    print '(a)', 'periodic images: ' // fluidray_get_last_error(ctx)
    failures = failures + 1
  end if
  periodic(4) = 0
  frame%step = 9
  status = fluidray_execute(ctx, frame)
  message = fluidray_get_last_error(ctx)
  if (status /= FLUIDRAY_ERROR_INVALID_ARGUMENT .or. &
      index(message, 'is owned by this rank (0) but is not marked periodic') == 0) then
    print '(a, i0, a, a)', 'own ghost not periodic: ', status, ': ', message
    failures = failures + 1
  end if
  status = fluidray_get_info(ctx, info)
  if (info%last_failed_step /= 9 .or. info%last_step /= 8) failures = failures + 1
  ! API 0.6: the same ghosts by global id alone (particle_id, owned and ghosts): no owners, no
  ! flags; then a ghost whose id no particle has, refused by name.
  allocate(ids(n))
  do i = 1, n - 60
    ids(i) = 100 + i
  end do
  do i = 1, 60
    ids(n - 60 + i) = 100 + i
  end do
  frame%ghost_owner%data = c_null_ptr
  frame%ghost_owner_index%data = c_null_ptr
  frame%ghost_periodic%data = c_null_ptr
  frame%particle_id = fluidray_view_i64(ids(1), 1)
  frame%step = 10
  status = fluidray_execute(ctx, frame)
  if (status /= FLUIDRAY_SUCCESS) then
    print '(a)', 'ghosts by id: ' // fluidray_get_last_error(ctx)
    failures = failures + 1
  end if
  ids(n - 60 + 2) = 7
  frame%step = 11
  status = fluidray_execute(ctx, frame)
  message = fluidray_get_last_error(ctx)
  if (status /= FLUIDRAY_ERROR_INVALID_ARGUMENT .or. &
      index(message, 'frame->particle_id is 7 at ghost 1') == 0 .or. &
      index(message, 'no rank owns a particle with that id') == 0) then
    print '(a, i0, a, a)', 'unknown ghost id: ', status, ': ', message
    failures = failures + 1
  end if
  frame%particle_id%data = c_null_ptr
  frame%owned_count = n
  frame%ghost_count = 0
  status = fluidray_ghost_width_needed(ctx, 0.5d0, width)
  if (status /= FLUIDRAY_SUCCESS .or. width /= 1.5d0) then
    print '(a, f8.3)', 'ghost width needed for h_max = 0.5: ', width
    failures = failures + 1
  end if

  ! The steering calls without a server: nothing to wait for, no command, no endpoint.
  status = fluidray_wait(ctx)
  if (status /= FLUIDRAY_SUCCESS) failures = failures + 1
  status = fluidray_next_command(ctx, command)
  if (status /= FLUIDRAY_SUCCESS .or. command%struct_size /= 88 .or. &
      command%kind /= FLUIDRAY_COMMAND_NONE .or. fluidray_command_name(command) /= '') then
    print '(a, i0, a, i0)', 'next_command: status ', status, ', kind ', command%kind
    failures = failures + 1
  end if
  status = fluidray_declare_parameter(ctx, 'inflow.speed', 0d0, 2d0, 1d0, 'inflow speed, m/s')
  if (status /= FLUIDRAY_SUCCESS) failures = failures + 1
  status = fluidray_declare_parameter(ctx, 'inflow speed', 0d0, 2d0, 1d0)
  message = fluidray_get_last_error(ctx)
  if (status /= FLUIDRAY_ERROR_INVALID_ARGUMENT .or. index(message, "name 'inflow speed'") == 0) then
    print '(a, a)', 'declare_parameter: ', message
    failures = failures + 1
  end if
  status = fluidray_get_server_endpoint(ctx, endpoint)
  if (status /= FLUIDRAY_SUCCESS .or. endpoint /= '') failures = failures + 1
  status = fluidray_context_destroy(ctx)

  ! A context serving frames on a free loopback port; the stub has no frame server.
  status = fluidray_config_init(cfg)
  cfg%comm = MPI_COMM_WORLD
  call fluidray_c_chars('tcp://127.0.0.1:*', endpoint_chars)
  cfg%serve_endpoint = c_loc(endpoint_chars)
  status = fluidray_context_create(cfg, served)
  message = fluidray_get_last_error(c_null_ptr)
  if (info%is_stub /= 0) then
    if (status /= FLUIDRAY_ERROR_UNSUPPORTED .or. index(message, 'config->serve_endpoint') == 0) then
      print '(a, i0, a, a)', 'stub with an endpoint: ', status, ': ', message
      failures = failures + 1
    end if
  else
    if (status /= FLUIDRAY_SUCCESS) then
      print '(a, a)', 'create with an endpoint: ', message
      failures = failures + 1
    else
      status = fluidray_get_server_endpoint(served, endpoint)
      print '(a, a)', 'serving on ', endpoint
      if (index(endpoint, 'tcp://127.0.0.1:') /= 1 .or. index(endpoint, '*') /= 0) &
        failures = failures + 1
      status = fluidray_context_destroy(served)
    end if
  end if

  call MPI_Finalize(ierr)
  if (failures /= 0) then
    print '(a, i0, a)', 'fortran frame: FAILED (', failures, ')'
    stop 1
  end if
  print '(a)', 'fortran frame: OK'
end program
