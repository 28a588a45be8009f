cmake_minimum_required(VERSION 3.18)
project(penumbra VERSION 0.1.0 LANGUAGES C)

# C11 for the renderer; C++17 only in reference/ (CGAL) and tools/compare (OpenImageIO),
# each enabling CXX in its own directory.
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# No FMA contraction: results are bit-identical for a given seed on any x86-64 build of the
# same source, whatever -march the compiler picks. The few fused multiply-adds the hot loops
# want are written out (pn_fma, src/include/penumbra/util/simd.h): one IEEE operation, the same bits everywhere.
# -fno-trapping-math lets the vectoriser if-convert compares and divisions (we never read
# floating-point exception flags); it changes no result.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-trapping-math)
# Functions at 64-byte boundaries: the soft-shadow kernel's speed moves by 3-4 % with where the
# linker happens to place it (the same source measured 3.7 % apart between two commits that
# only touched other files); with this alignment the current build measured at the fast end
# (README, Performance). Changes no result.
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG -falign-functions=64")

option(PENUMBRA_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(PENUMBRA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_package(Threads REQUIRED)
# Embree 3 (Debian's libembree-dev): the shadow-ray back-end for large scenes. Optional: without
# it `--visibility embree` is a clear error and AUTO uses our BVH.
option(PENUMBRA_EMBREE "Use Embree 3 when found" ON)
if(PENUMBRA_EMBREE)
  find_package(embree 3 CONFIG QUIET)
endif()
if(embree_FOUND)
  message(STATUS "Embree ${EMBREE_VERSION}: visibility back-end enabled")
else()
  message(STATUS "Embree 3 not found: no Embree visibility back-end")
endif()

# Open MPI: `mpirun -n N penumbra render|reference` (src/mpi/). Optional: without it no
# penumbra-mpi is built and everything else is unchanged.
option(PENUMBRA_MPI "Build penumbra-mpi when MPI is found" ON)
if(PENUMBRA_MPI)
  find_package(MPI COMPONENTS C QUIET)
endif()
if(MPI_C_FOUND)
  message(STATUS "MPI ${MPI_C_VERSION}: penumbra-mpi enabled")
else()
  message(STATUS "MPI not found: no penumbra-mpi")
endif()

enable_testing()
add_subdirectory(src)
add_subdirectory(reference)
if(MPI_C_FOUND)
  add_subdirectory(src/mpi)
endif()
add_subdirectory(tools)
add_subdirectory(tests)
