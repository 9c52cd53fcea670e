! fluidray.f90 — Fortran 2008 interface to the fluidray C ABI (fluidray.h) through iso_c_binding;
! compile it with the solver (gfortran/mpifort fluidray.f90 ...) and link -lfluidray.
module fluidray
  use, intrinsic :: iso_c_binding
  implicit none
  private :: c_string, f_string

  ! Communicator value meaning "no MPI" (one process, MPI is never called).
  integer(c_int32_t), parameter :: FLUIDRAY_COMM_NONE = -1

  ! fluidray_status
  integer(c_int), parameter :: FLUIDRAY_SUCCESS = 0
  integer(c_int), parameter :: FLUIDRAY_ERROR_INVALID_ARGUMENT = 1
  integer(c_int), parameter :: FLUIDRAY_ERROR_INVALID_OPERATION = 2
  integer(c_int), parameter :: FLUIDRAY_ERROR_OUT_OF_MEMORY = 3
  integer(c_int), parameter :: FLUIDRAY_ERROR_PREPROCESS = 4
  integer(c_int), parameter :: FLUIDRAY_ERROR_RENDER = 5
  integer(c_int), parameter :: FLUIDRAY_ERROR_IO = 6
  integer(c_int), parameter :: FLUIDRAY_ERROR_MPI = 7
  integer(c_int), parameter :: FLUIDRAY_ERROR_UNSUPPORTED = 8
  integer(c_int), parameter :: FLUIDRAY_ERROR_UNKNOWN = 9
  ! fluidray_type
  integer(c_int32_t), parameter :: FLUIDRAY_TYPE_FLOAT32 = 0
  integer(c_int32_t), parameter :: FLUIDRAY_TYPE_FLOAT64 = 1
  integer(c_int32_t), parameter :: FLUIDRAY_TYPE_INT32 = 2
  integer(c_int32_t), parameter :: FLUIDRAY_TYPE_INT64 = 3
  ! fluidray_kind
  integer(c_int32_t), parameter :: FLUIDRAY_KIND_INNER = 0
  integer(c_int32_t), parameter :: FLUIDRAY_KIND_ISOLATED = 1
  integer(c_int32_t), parameter :: FLUIDRAY_KIND_WALL = 2
  integer(c_int32_t), parameter :: FLUIDRAY_KIND_FREE_SURFACE = 3
  ! fluidray_mode
  integer(c_int), parameter :: FLUIDRAY_MODE_OPAQUE = 0
  integer(c_int), parameter :: FLUIDRAY_MODE_SHADOWS = 1
  integer(c_int), parameter :: FLUIDRAY_MODE_AO = 2
  integer(c_int), parameter :: FLUIDRAY_MODE_TRANSPARENT = 3
  ! fluidray_colormap
  integer(c_int), parameter :: FLUIDRAY_COLORMAP_VIRIDIS = 0
  integer(c_int), parameter :: FLUIDRAY_COLORMAP_COOLWARM = 1
  integer(c_int), parameter :: FLUIDRAY_COLORMAP_GREYSCALE = 2
  ! fluidray_distribution
  integer(c_int32_t), parameter :: FLUIDRAY_DISTRIBUTION_AUTO = 0
  integer(c_int32_t), parameter :: FLUIDRAY_DISTRIBUTION_HALO = 1
  integer(c_int32_t), parameter :: FLUIDRAY_DISTRIBUTION_GATHER = 2
  ! fluidray_command_kind
  integer(c_int32_t), parameter :: FLUIDRAY_COMMAND_NONE = 0
  integer(c_int32_t), parameter :: FLUIDRAY_COMMAND_PAUSE = 1
  integer(c_int32_t), parameter :: FLUIDRAY_COMMAND_RESUME = 2
  integer(c_int32_t), parameter :: FLUIDRAY_COMMAND_STOP = 3
  integer(c_int32_t), parameter :: FLUIDRAY_COMMAND_SET = 4

  ! fluidray_array: a strided view of solver memory (data = c_loc(first element)).
  type, bind(c) :: fluidray_array
    type(c_ptr) :: data = c_null_ptr
    integer(c_int32_t) :: type = 0
    integer(c_int32_t) :: components = 0
    integer(c_int64_t) :: stride = 0
  end type

  ! fluidray_attribute: name must point at a NUL-terminated character array with the target attribute.
  type, bind(c) :: fluidray_attribute
    type(c_ptr) :: name = c_null_ptr
    type(fluidray_array) :: array
  end type

  ! fluidray_config: call fluidray_config_init first (it sets struct_size); set out_dir and
  ! color_by with the setters below, the serve_* files and endpoint with fluidray_c_chars.
  type, bind(c) :: fluidray_config
    integer(c_int32_t) :: struct_size
    integer(c_int32_t) :: comm, width, height, mode, threads, every
    integer(c_int32_t) :: write_images, write_stats, keep_image, colormap, distribution
    type(c_ptr) :: out_dir, color_by
    real(c_double) :: range_min, range_max
    integer(c_int32_t) :: auto_range, camera_auto
    real(c_double) :: eye(3), target(3), up(3)
    real(c_double) :: fov_deg
    ! API 0.3: the frame server and asynchronous frames (0 / c_null_ptr = the defaults).
    type(c_ptr) :: serve_endpoint
    integer(c_int32_t) :: serve_allow_remote, serve_max_clients
    type(c_ptr) :: serve_secret_key_file, serve_allow_list_file
    real(c_double) :: serve_heartbeat_s, serve_timeout_s
    integer(c_int32_t) :: async, reduced_scale
    ! API 0.5: the error-bounded mode (0 = the default settings).
    real(c_double) :: tolerance
  end type

  ! fluidray_frame: call fluidray_frame_init first (it sets struct_size).
  type, bind(c) :: fluidray_frame
    integer(c_int32_t) :: struct_size, reserved
    integer(c_int64_t) :: step
    real(c_double) :: time, solver_step_s
    integer(c_int64_t) :: owned_count, ghost_count
    real(c_double) :: constant_h
    type(fluidray_array) :: position, velocity, smoothing_length, kind
    type(c_ptr) :: attributes
    integer(c_int64_t) :: attribute_count
    type(fluidray_array) :: neighbour_offsets, neighbour_indices
    ! API 0.4: the solver's ghosts (ghost_count elements each) and how its lists were built.
    type(fluidray_array) :: ghost_owner, ghost_owner_index, ghost_periodic
    real(c_double) :: ghost_width, neighbour_radius
    integer(c_int32_t) :: neighbour_half, neighbour_self
    ! API 0.6: a global id per particle (owned + ghosts, int64), instead of the owner arrays.
    type(fluidray_array) :: particle_id
  end type

  ! fluidray_info: counters and timings of a context.
  type, bind(c) :: fluidray_info
    integer(c_int32_t) :: struct_size, last_status
    integer(c_int64_t) :: execute_calls, frames_processed, frames_rendered, frames_failed, last_step
    real(c_double) :: last_time
    integer(c_int64_t) :: last_owned, last_ghosts, last_particles, thick_particles
    real(c_double) :: preprocess_s, render_s, gather_s
    integer(c_int32_t) :: rank, size, is_stub, reserved
    ! API 0.3
    real(c_double) :: blocked_s
    integer(c_int64_t) :: frames_skipped, frames_published
    integer(c_int32_t) :: server_clients, async
    ! API 0.4: the last failed frame call (-1 = none).
    integer(c_int64_t) :: last_failed_step
    integer(c_int32_t) :: last_failed_rank, reserved2
  end type

  ! fluidray_command: what fluidray_next_command hands the solver (name: see fluidray_command_name).
  type, bind(c) :: fluidray_command
    integer(c_int32_t) :: struct_size, kind
    integer(c_int64_t) :: seq
    real(c_double) :: value
    character(kind=c_char) :: name(64)
  end type

  interface
    ! ABI version of the library (its SONAME number).
    function fluidray_abi_version() bind(c, name="fluidray_abi_version")
      import :: c_int32_t
      integer(c_int32_t) :: fluidray_abi_version
    end function
    ! API version numbers of the library.
    subroutine fluidray_api_version(major, minor, patch) bind(c, name="fluidray_api_version")
      import :: c_int32_t
      integer(c_int32_t), intent(out) :: major, minor, patch
    end subroutine
    ! The sized C calls behind fluidray_config_init, fluidray_frame_init, fluidray_get_info and
    ! fluidray_next_command.
    function fluidray_config_init_sized(config, struct_size) &
        bind(c, name="fluidray_config_init_sized")
      import :: c_int, c_int32_t, fluidray_config
      type(fluidray_config), intent(out) :: config
      integer(c_int32_t), value :: struct_size
      integer(c_int) :: fluidray_config_init_sized
    end function
    function fluidray_frame_init_sized(frame, struct_size) bind(c, name="fluidray_frame_init_sized")
      import :: c_int, c_int32_t, fluidray_frame
      type(fluidray_frame), intent(out) :: frame
      integer(c_int32_t), value :: struct_size
      integer(c_int) :: fluidray_frame_init_sized
    end function
    function fluidray_get_info_sized(ctx, info, struct_size) bind(c, name="fluidray_get_info_sized")
      import :: c_int, c_int32_t, c_ptr, fluidray_info
      type(c_ptr), value :: ctx
      type(fluidray_info), intent(out) :: info
      integer(c_int32_t), value :: struct_size
      integer(c_int) :: fluidray_get_info_sized
    end function
    function fluidray_next_command_sized(ctx, command, struct_size) &
        bind(c, name="fluidray_next_command_sized")
      import :: c_int, c_int32_t, c_ptr, fluidray_command
      type(c_ptr), value :: ctx
      type(fluidray_command), intent(out) :: command
      integer(c_int32_t), value :: struct_size
      integer(c_int) :: fluidray_next_command_sized
    end function
    ! Creates a context (collective over config%comm).
    function fluidray_context_create(config, ctx) bind(c, name="fluidray_context_create")
      import :: c_int, c_ptr, fluidray_config
      type(fluidray_config), intent(in) :: config
      type(c_ptr), intent(out) :: ctx
      integer(c_int) :: fluidray_context_create
    end function
    ! Destroys a context (collective).
    function fluidray_context_destroy(ctx) bind(c, name="fluidray_context_destroy")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int) :: fluidray_context_destroy
    end function
    ! Hands one timestep over (collective).
    function fluidray_execute(ctx, frame) bind(c, name="fluidray_execute")
      import :: c_int, c_ptr, fluidray_frame
      type(c_ptr), value :: ctx
      type(fluidray_frame), intent(in) :: frame
      integer(c_int) :: fluidray_execute
    end function
    ! Renders the last model again with the current camera, mode and colours (collective).
    function fluidray_render_again(ctx) bind(c, name="fluidray_render_again")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int) :: fluidray_render_again
    end function
    ! Last image on rank 0 (rgba: c_ptr to width*height*4 bytes); c_null_ptr elsewhere.
    function fluidray_get_image(ctx, rgba, width, height) bind(c, name="fluidray_get_image")
      import :: c_int, c_int32_t, c_ptr
      type(c_ptr), value :: ctx
      type(c_ptr), intent(out) :: rgba
      integer(c_int32_t), intent(out) :: width, height
      integer(c_int) :: fluidray_get_image
    end function
    ! Explicit pinhole camera (world units, vertical fov in degrees).
    function fluidray_set_camera(ctx, eye, target, up, fov_deg) bind(c, name="fluidray_set_camera")
      import :: c_int, c_ptr, c_double
      type(c_ptr), value :: ctx
      real(c_double), intent(in) :: eye(3), target(3), up(3)
      real(c_double), value :: fov_deg
      integer(c_int) :: fluidray_set_camera
    end function
    ! Automatic camera framing the fluid.
    function fluidray_set_camera_auto(ctx) bind(c, name="fluidray_set_camera_auto")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int) :: fluidray_set_camera_auto
    end function
    ! Render mode (FLUIDRAY_MODE_*).
    function fluidray_set_mode(ctx, mode) bind(c, name="fluidray_set_mode")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int), value :: mode
      integer(c_int) :: fluidray_set_mode
    end function
    ! Image size in pixels.
    function fluidray_set_image_size(ctx, width, height) bind(c, name="fluidray_set_image_size")
      import :: c_int, c_int32_t, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int32_t), value :: width, height
      integer(c_int) :: fluidray_set_image_size
    end function
    ! 1: render and keep the image even when nothing is written.
    function fluidray_set_keep_image(ctx, keep) bind(c, name="fluidray_set_keep_image")
      import :: c_int, c_int32_t, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int32_t), value :: keep
      integer(c_int) :: fluidray_set_keep_image
    end function
    ! Removes all static triangles.
    function fluidray_clear_triangles(ctx) bind(c, name="fluidray_clear_triangles")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int) :: fluidray_clear_triangles
    end function
    ! How several ranks build the model from the next frame on (FLUIDRAY_DISTRIBUTION_*).
    function fluidray_set_distribution(ctx, distribution) bind(c, name="fluidray_set_distribution")
      import :: c_int, c_int32_t, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int32_t), value :: distribution
      integer(c_int) :: fluidray_set_distribution
    end function
    ! Static triangles (vertices 3 x real, indices 3 x integer per triangle, 0-based); copied.
    function fluidray_add_triangles(ctx, vertices, vertex_count, indices, triangle_count, rgb) &
        bind(c, name="fluidray_add_triangles")
      import :: c_int, c_int64_t, c_ptr, c_float, fluidray_array
      type(c_ptr), value :: ctx
      type(fluidray_array), intent(in) :: vertices, indices
      integer(c_int64_t), value :: vertex_count, triangle_count
      real(c_float), intent(in) :: rgb(3)
      integer(c_int) :: fluidray_add_triangles
    end function
    ! Waits for the frame running in the background (async) and returns its status (collective).
    function fluidray_wait(ctx) bind(c, name="fluidray_wait")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      integer(c_int) :: fluidray_wait
    end function
    ! How wide a ghost layer fluidray needs (length units) for the largest h of a frame.
    function fluidray_ghost_width_needed(ctx, h_max, width) &
        bind(c, name="fluidray_ghost_width_needed")
      import :: c_int, c_ptr, c_double
      type(c_ptr), value :: ctx
      real(c_double), value :: h_max
      real(c_double), intent(out) :: width
      integer(c_int) :: fluidray_ghost_width_needed
    end function

    ! The raw C calls behind the string wrappers below.
    function fluidray_version_string_c() bind(c, name="fluidray_version_string")
      import :: c_ptr
      type(c_ptr) :: fluidray_version_string_c
    end function
    function fluidray_get_last_error_c(ctx) bind(c, name="fluidray_get_last_error")
      import :: c_ptr
      type(c_ptr), value :: ctx
      type(c_ptr) :: fluidray_get_last_error_c
    end function
    function fluidray_set_output_c(ctx, out_dir, write_images, write_stats) &
        bind(c, name="fluidray_set_output")
      import :: c_int, c_int32_t, c_ptr, c_char
      type(c_ptr), value :: ctx
      character(kind=c_char), intent(in) :: out_dir(*)
      integer(c_int32_t), value :: write_images, write_stats
      integer(c_int) :: fluidray_set_output_c
    end function
    function fluidray_set_color_map_c(ctx, name, colormap, range_min, range_max, auto_range) &
        bind(c, name="fluidray_set_color_map")
      import :: c_int, c_int32_t, c_ptr, c_char, c_double
      type(c_ptr), value :: ctx
      character(kind=c_char), intent(in) :: name(*)
      integer(c_int), value :: colormap
      real(c_double), value :: range_min, range_max
      integer(c_int32_t), value :: auto_range
      integer(c_int) :: fluidray_set_color_map_c
    end function
    function fluidray_write_image_c(ctx, path) bind(c, name="fluidray_write_image")
      import :: c_int, c_ptr, c_char
      type(c_ptr), value :: ctx
      character(kind=c_char), intent(in) :: path(*)
      integer(c_int) :: fluidray_write_image_c
    end function
    function fluidray_declare_parameter_c(ctx, name, min, max, value, description) &
        bind(c, name="fluidray_declare_parameter")
      import :: c_int, c_ptr, c_char, c_double
      type(c_ptr), value :: ctx
      character(kind=c_char), intent(in) :: name(*), description(*)
      real(c_double), value :: min, max, value
      integer(c_int) :: fluidray_declare_parameter_c
    end function
    function fluidray_get_server_endpoint_c(ctx, endpoint) &
        bind(c, name="fluidray_get_server_endpoint")
      import :: c_int, c_ptr
      type(c_ptr), value :: ctx
      type(c_ptr), intent(out) :: endpoint
      integer(c_int) :: fluidray_get_server_endpoint_c
    end function
    function c_strlen(s) bind(c, name="strlen")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
      integer(c_size_t) :: c_strlen
    end function
  end interface

contains

  ! Fills config with the documented defaults and struct_size = c_sizeof(config).
  function fluidray_config_init(config) result(status)
    type(fluidray_config), intent(out) :: config
    integer(c_int) :: status
    status = fluidray_config_init_sized(config, int(c_sizeof(config), c_int32_t))
  end function

  ! Fills frame with zeros, absent arrays, solver_step_s = -1 and struct_size.
  function fluidray_frame_init(frame) result(status)
    type(fluidray_frame), intent(out) :: frame
    integer(c_int) :: status
    status = fluidray_frame_init_sized(frame, int(c_sizeof(frame), c_int32_t))
  end function

  ! Counters and last timings (last_status says whether the last frame call failed).
  function fluidray_get_info(ctx, info) result(status)
    type(c_ptr), intent(in) :: ctx
    type(fluidray_info), intent(out) :: info
    integer(c_int) :: status
    status = fluidray_get_info_sized(ctx, info, int(c_sizeof(info), c_int32_t))
  end function

  ! The next command a steering client queued, or kind FLUIDRAY_COMMAND_NONE (collective).
  function fluidray_next_command(ctx, command) result(status)
    type(c_ptr), intent(in) :: ctx
    type(fluidray_command), intent(out) :: command
    integer(c_int) :: status
    status = fluidray_next_command_sized(ctx, command, int(c_sizeof(command), c_int32_t))
  end function

  ! The parameter a FLUIDRAY_COMMAND_SET names, as a Fortran string.
  function fluidray_command_name(command) result(s)
    type(fluidray_command), intent(in) :: command
    character(len=:), allocatable :: s
    integer :: i, n
    n = 0
    do while (n < size(command%name))
      if (command%name(n + 1) == c_null_char) exit
      n = n + 1
    end do
    allocate(character(len=n) :: s)
    do i = 1, n
      s(i:i) = command%name(i)
    end do
  end function

  ! Declares (or updates) a solver parameter steering clients may set within [min, max].
  function fluidray_declare_parameter(ctx, name, min, max, value, description) result(status)
    type(c_ptr), intent(in) :: ctx
    character(len=*), intent(in) :: name
    real(c_double), intent(in) :: min, max, value
    character(len=*), intent(in), optional :: description
    integer(c_int) :: status
    if (present(description)) then
      status = fluidray_declare_parameter_c(ctx, c_string(name), min, max, value, &
                                            c_string(description))
    else
      status = fluidray_declare_parameter_c(ctx, c_string(name), min, max, value, c_string(''))
    end if
  end function

  ! The frame server's bound endpoint on rank 0; "" elsewhere and without a server.
  function fluidray_get_server_endpoint(ctx, endpoint) result(status)
    type(c_ptr), intent(in) :: ctx
    character(len=:), allocatable, intent(out) :: endpoint
    integer(c_int) :: status
    type(c_ptr) :: p
    p = c_null_ptr
    status = fluidray_get_server_endpoint_c(ctx, p)
    endpoint = f_string(p)
  end function

  ! A NUL-terminated copy of s for a string field of fluidray_config:
  !   call fluidray_c_chars('tcp://127.0.0.1:*', endpoint); cfg%serve_endpoint = c_loc(endpoint)
  ! with endpoint declared character(kind=c_char), allocatable, target :: endpoint(:); it must
  ! live until fluidray_context_create returns (the library copies the string).
  subroutine fluidray_c_chars(s, chars)
    character(len=*), intent(in) :: s
    character(kind=c_char), allocatable, intent(out) :: chars(:)
    integer :: i
    allocate(chars(len_trim(s) + 1))
    do i = 1, len_trim(s)
      chars(i) = s(i:i)
    end do
    chars(len_trim(s) + 1) = c_null_char
  end subroutine

  ! Fortran string -> NUL-terminated C string.
  pure function c_string(s) result(c)
    character(len=*), intent(in) :: s
    character(kind=c_char, len=len_trim(s) + 1) :: c
    c = trim(s) // c_null_char
  end function

  ! NUL-terminated C string -> Fortran string ("" for c_null_ptr).
  function f_string(p) result(s)
    type(c_ptr), intent(in) :: p
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    if (.not. c_associated(p)) then
      s = ""
      return
    end if
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate(character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function

  ! Library version "major.minor.patch".
  function fluidray_version_string() result(s)
    character(len=:), allocatable :: s
    s = f_string(fluidray_version_string_c())
  end function

  ! Last error of ctx (c_null_ptr: of calls without a context); reading clears it.
  function fluidray_get_last_error(ctx) result(s)
    type(c_ptr), intent(in) :: ctx
    character(len=:), allocatable :: s
    s = f_string(fluidray_get_last_error_c(ctx))
  end function

  ! Output folder ("" = none) and what rank 0 writes there (0/1).
  function fluidray_set_output(ctx, out_dir, write_images, write_stats) result(status)
    type(c_ptr), intent(in) :: ctx
    character(len=*), intent(in) :: out_dir
    integer, intent(in) :: write_images, write_stats
    integer(c_int) :: status
    status = fluidray_set_output_c(ctx, c_string(out_dir), int(write_images, c_int32_t), &
                                   int(write_stats, c_int32_t))
  end function

  ! Colour maps attribute name ("" = off) over [range_min, range_max], or the data range (auto_range 1).
  function fluidray_set_color_map(ctx, name, colormap, range_min, range_max, auto_range) result(status)
    type(c_ptr), intent(in) :: ctx
    character(len=*), intent(in) :: name
    integer, intent(in) :: colormap, auto_range
    real(c_double), intent(in) :: range_min, range_max
    integer(c_int) :: status
    status = fluidray_set_color_map_c(ctx, c_string(name), int(colormap, c_int), range_min, &
                                      range_max, int(auto_range, c_int32_t))
  end function

  ! Writes the last image to path on rank 0.
  function fluidray_write_image(ctx, path) result(status)
    type(c_ptr), intent(in) :: ctx
    character(len=*), intent(in) :: path
    integer(c_int) :: status
    status = fluidray_write_image_c(ctx, c_string(path))
  end function

  ! A view of a contiguous real(8) array of shape (components, n): data, type and components.
  function fluidray_view_f64(first, components) result(a)
    real(c_double), intent(in), target :: first
    integer, intent(in) :: components
    type(fluidray_array) :: a
    a%data = c_loc(first)
    a%type = FLUIDRAY_TYPE_FLOAT64
    a%components = int(components, c_int32_t)
    a%stride = 0
  end function

  ! A view of a contiguous real(4) array of shape (components, n).
  function fluidray_view_f32(first, components) result(a)
    real(c_float), intent(in), target :: first
    integer, intent(in) :: components
    type(fluidray_array) :: a
    a%data = c_loc(first)
    a%type = FLUIDRAY_TYPE_FLOAT32
    a%components = int(components, c_int32_t)
    a%stride = 0
  end function

  ! A view of a contiguous integer(4) array of shape (components, n).
  function fluidray_view_i32(first, components) result(a)
    integer(c_int32_t), intent(in), target :: first
    integer, intent(in) :: components
    type(fluidray_array) :: a
    a%data = c_loc(first)
    a%type = FLUIDRAY_TYPE_INT32
    a%components = int(components, c_int32_t)
    a%stride = 0
  end function

  ! A view of a contiguous integer(8) array of shape (components, n) (API 0.6: particle_id).
  function fluidray_view_i64(first, components) result(a)
    integer(c_int64_t), intent(in), target :: first
    integer, intent(in) :: components
    type(fluidray_array) :: a
    a%data = c_loc(first)
    a%type = FLUIDRAY_TYPE_INT64
    a%components = int(components, c_int32_t)
    a%stride = 0
  end function

end module fluidray
