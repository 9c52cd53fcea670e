# Fortran test: compiles the installed-style module include/fluidray/fluidray.f90 and a small
# program with mpifort (gfortran underneath) against a fluidray library, then runs it.
# -DFC=mpifort -DMODULE=fluidray.f90 -DPROGRAM=fortran_frame.f90 -DLIBDIR=... -DLIB=fluidray
# -DWORK=dir -DMPIEXEC=mpirun "-DMPIEXEC_FLAGS=..." ["-DFFLAGS=..." extra compiler flags]
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(
  COMMAND ${FC} -std=f2008 -Wall -Werror -fimplicit-none ${FFLAGS} -J ${WORK} -o ${WORK}/fortran_frame
          ${MODULE} ${PROGRAM} -L${LIBDIR} -l${LIB} -Wl,-rpath,${LIBDIR}
  WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compiling the Fortran program failed:\n${out}${err}")
endif()
# MPIEXEC_FLAGS arrives as a CMake list.
execute_process(COMMAND ${MPIEXEC} ${MPIEXEC_FLAGS} -np 1 ${WORK}/fortran_frame
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the Fortran program failed (${rc})")
endif()
