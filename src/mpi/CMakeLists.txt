# penumbra-mpi: `mpirun -n N penumbra render|reference ...` (dist.h), built only when CMake finds
# MPI (Open MPI: openmpi-bin, libopenmpi-dev). Without it everything else builds and runs, and
# penumbra refuses to run under an MPI launcher with more than one rank.
add_executable(penumbra-mpi mpi_main.c dist_mpi.c)
target_link_libraries(penumbra-mpi PRIVATE penumbra_reference penumbra_cli MPI::MPI_C PkgConfig::JANSSON)
target_include_directories(penumbra-mpi PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(penumbra-mpi PRIVATE PN_VERSION="${PROJECT_VERSION}")
set_target_properties(penumbra-mpi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
