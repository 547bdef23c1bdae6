cmake_minimum_required(VERSION 3.16)
project(dustagg VERSION 0.1.0 LANGUAGES CXX)

# One plugin library, dustaggplugin.so, that LAMMPS loads with `plugin load`, plus the
# host-independent kernel tests and (when LIGGGHTS is found) the LIGGGHTS launcher.
#
# Where the LAMMPS headers come from:
#   -DLAMMPS_HEADERS=<dir>   a directory holding lammps.h, pointers.h, pair.h ... : the `src/`
#                            folder of a LAMMPS source tree or `<prefix>/include/lammps` of an
#                            install. MPI is then taken from find_package(MPI): use the MPI
#                            that LAMMPS was built with (e.g. -DMPI_CXX_COMPILER=mpicxx).
#   (default)                the headers shipped in the `lammps` Python wheel, found through
#                            the Python module, with the MPICH of the `mpich` wheel.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DUSTAGG_BUILD_TESTS "Build the C++ kernel tests (GoogleTest)" ON)
option(DUSTAGG_PYTHON_INSTALL "Install the plugin into the Python package (scikit-build)" OFF)
set(LAMMPS_HEADERS "" CACHE PATH "Directory with the LAMMPS headers (lammps.h, pair.h, ...)")
set(LAMMPS_SMALLBIG_DEF "LAMMPS_SMALLBIG" CACHE STRING "LAMMPS integer size define of the target LAMMPS")

# ---- host-independent physics -------------------------------------------------------
add_library(dustagg_kernels INTERFACE)
target_include_directories(dustagg_kernels INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/kernels)

# ---- LAMMPS headers and MPI ----------------------------------------------------------
if(LAMMPS_HEADERS)
  if(NOT EXISTS "${LAMMPS_HEADERS}/pair.h")
    message(FATAL_ERROR "LAMMPS_HEADERS=${LAMMPS_HEADERS} has no pair.h: point it at a LAMMPS "
                        "source tree's src/ or an install's include/lammps")
  endif()
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(DUSTAGG_MPI_TARGET MPI::MPI_CXX)
  message(STATUS "dustagg: LAMMPS headers from ${LAMMPS_HEADERS}")
else()
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import importlib.util as u, os; s = u.find_spec('lammps'); print(os.path.join(os.path.dirname(s.origin), 'include', 'lammps'))"
    OUTPUT_VARIABLE LAMMPS_HEADERS OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0 OR NOT EXISTS "${LAMMPS_HEADERS}/pair.h")
    message(FATAL_ERROR "dustagg: the `lammps` Python module (pip install lammps==2025.7.22.4.0) "
                        "was not found by ${Python_EXECUTABLE}, or ships no headers; "
                        "or pass -DLAMMPS_HEADERS=<dir>")
  endif()
  # mpi.h of the `mpich` wheel: found through its file list, so it is found inside pip's
  # build isolation (a temporary prefix) as well as in a venv (<prefix>/include)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys\nfrom importlib import metadata as m\ntry:\n  h = [f.locate() for f in m.files('mpich') or [] if str(f).endswith('include/mpi.h')]\nexcept m.PackageNotFoundError:\n  h = []\nprint(os.path.dirname(os.path.abspath(h[0])) if h else os.path.join(sys.prefix, 'include'))"
    OUTPUT_VARIABLE _mpi_inc OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT EXISTS "${_mpi_inc}/mpi.h")
    message(FATAL_ERROR "dustagg: no mpi.h in ${_mpi_inc}: install the `mpich` wheel "
                        "(pip install mpich==5.0.2) into the same environment as `lammps`")
  endif()
  # the LAMMPS wheel the plugin is compiled against: dustagg.plugin refuses another at run time
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "from importlib import metadata as m; print(m.version('lammps'))"
    OUTPUT_VARIABLE DUSTAGG_LAMMPS_WHEEL OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    set(DUSTAGG_LAMMPS_WHEEL "")
  endif()
  add_library(dustagg_mpi INTERFACE)
  target_include_directories(dustagg_mpi SYSTEM INTERFACE ${_mpi_inc})
  set(DUSTAGG_MPI_TARGET dustagg_mpi)
  message(STATUS "dustagg: LAMMPS headers from the Python wheel: ${LAMMPS_HEADERS}")
endif()

# ---- the LAMMPS plugin ---------------------------------------------------------------
add_library(dustaggplugin MODULE
  plugin/dustaggplugin.cpp
  pair_style_jkr/pair_jkr_dt.cpp
  pair_style_jkr/pair_jkr_dt_omp.cpp
  pair_style_jkr/fix_jkr_dt_store.cpp
  pair_style_jkr/fix_wall_jkr_dt.cpp
  pair_style_jkr/compute_jkr_dt.cpp
  fix_rolling/fix_rolling_dt.cpp
)
target_include_directories(dustaggplugin PRIVATE ${LAMMPS_HEADERS} pair_style_jkr fix_rolling)
target_compile_definitions(dustaggplugin PRIVATE ${LAMMPS_SMALLBIG_DEF}
                           DUSTAGG_VERSION="${PROJECT_VERSION}")
target_link_libraries(dustaggplugin PRIVATE dustagg_kernels ${DUSTAGG_MPI_TARGET})
set_target_properties(dustaggplugin PROPERTIES PREFIX "" SUFFIX ".so")
# OpenMP for pair jkr/dt/omp (kernels/pair_loop.h PairLoop::run); without it the style runs on
# one thread. The thread count is passed to every parallel region (comm->nthreads), so the
# plugin does not depend on which OpenMP runtime's ICVs `package omp` set.
find_package(OpenMP COMPONENTS CXX)
option(DUSTAGG_OPENMP "Build the threaded pair jkr/dt/omp with OpenMP" ON)
if(DUSTAGG_OPENMP AND OpenMP_CXX_FOUND)
  target_link_libraries(dustaggplugin PRIVATE OpenMP::OpenMP_CXX)
  message(STATUS "dustagg: pair jkr/dt/omp with OpenMP ${OpenMP_CXX_VERSION}")
else()
  message(STATUS "dustagg: OpenMP off or not found: pair jkr/dt/omp runs on one thread")
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dustaggplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)
endif()
# Optional CPU-specific build of the plugin for a site that builds from source, e.g.
# -DDUSTAGG_ARCH=native (pip: -Ccmake.define.DUSTAGG_ARCH=native). Empty (default): the
# compiler's portable target, as in the wheel. -ffp-contract=off keeps a*b+c unfused, so the
# results are bit-identical to the portable build (AVX2: ~7 % fewer instructions in the pair
# loop, docs/benchmarks/callgrind_issue11.txt).
set(DUSTAGG_ARCH "" CACHE STRING "CPU of the plugin build (-march=...), empty: portable")
if(DUSTAGG_ARCH)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "DUSTAGG_ARCH needs GCC or Clang (-march, -ffp-contract)")
  endif()
  target_compile_options(dustaggplugin PRIVATE -march=${DUSTAGG_ARCH} -ffp-contract=off)
  message(STATUS "dustagg: plugin built for -march=${DUSTAGG_ARCH} (not portable)")
endif()

# lammps-version.txt beside the plugin: the `lammps` wheel version it was compiled against
# (empty for a site LAMMPS given by LAMMPS_HEADERS: no run-time check then)
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/lammps-version.txt" "${DUSTAGG_LAMMPS_WHEEL}\n")
if(DUSTAGG_PYTHON_INSTALL)
  install(TARGETS dustaggplugin LIBRARY DESTINATION lib)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/lammps-version.txt" DESTINATION lib)
else()
  install(TARGETS dustaggplugin LIBRARY DESTINATION lib/dustagg)
endif()

# ---- the LIGGGHTS launcher (liggghts/: same kernels, LIGGGHTS' API, OpenMPI) ------------
# Built when LIGGGHTS is found (skipped with a message otherwise); not part of the Python
# package build.
if(DUSTAGG_PYTHON_INSTALL)
  set(_lg_default OFF)
else()
  set(_lg_default ON)
endif()
option(DUSTAGG_BUILD_LIGGGHTS "Build the LIGGGHTS launcher dustagg-liggghts" ${_lg_default})
if(DUSTAGG_BUILD_LIGGGHTS)
  add_subdirectory(liggghts)
endif()

# ---- C++ kernel tests ----------------------------------------------------------------
if(DUSTAGG_BUILD_TESTS)
  enable_testing()
  # the friction step's floor (benchmarks/friction_floor.cpp, run by bench_friction_floor.py):
  # the kernels alone, no LAMMPS; -ffp-contract=off keeps its AVX2 loop bit for bit the
  # portable one. Its self-check (the vectorised loops give the kernels' results bit for bit)
  # is a test.
  add_executable(friction_floor benchmarks/friction_floor.cpp)
  target_link_libraries(friction_floor PRIVATE dustagg_kernels)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(friction_floor PRIVATE -ffp-contract=off -fopenmp-simd)
  endif()
  add_test(NAME FrictionFloor.VectorisedLoopsEqualTheKernels COMMAND friction_floor 256 3 1)
  find_package(GTest QUIET)
  if(GTest_FOUND)
    file(GLOB _kernel_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/test_*.cpp)
    add_executable(kernel_tests ${_kernel_tests})
    target_link_libraries(kernel_tests PRIVATE dustagg_kernels GTest::gtest_main)
    if(OpenMP_CXX_FOUND)
      target_link_libraries(kernel_tests PRIVATE OpenMP::OpenMP_CXX)
    endif()
    include(GoogleTest)
    # passive OpenMP waits: on a loaded machine spinning threads of the PairThreads tests
    # would cost seconds (the tests compare results, not speed)
    gtest_discover_tests(kernel_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
  else()
    message(STATUS "dustagg: GoogleTest not found, C++ kernel tests not built "
                   "(apt-get install libgtest-dev)")
  endif()
endif()

# the decks travel with the Python package, so the workflows find their templates
if(DUSTAGG_PYTHON_INSTALL)
  install(DIRECTORY inputs/ DESTINATION inputs FILES_MATCHING PATTERN "*.in" PATTERN "*.lmp")
endif()
