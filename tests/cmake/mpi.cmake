# Distributed runs over Open MPI (src/mpi/): run when penumbra-mpi is built, else registered as
# skips (failures with CI=true) naming the missing package.
set(PN_MPI_NEEDS "MPI (openmpi-bin libopenmpi-dev: no penumbra-mpi)")
execute_process(COMMAND /usr/bin/python3 -c "import mpi4py" RESULT_VARIABLE PN_MPI4PY_RC OUTPUT_QUIET ERROR_QUIET)
if(PN_MPI4PY_RC EQUAL 0)
  set(PN_HAVE_MPI4PY ON)
endif()
if(TARGET penumbra-mpi)
  # A test-only build that reports another version: the binary-mismatch check must refuse it.
  add_executable(penumbra-mpi-skew ${PROJECT_SOURCE_DIR}/src/mpi/mpi_main.c ${PROJECT_SOURCE_DIR}/src/mpi/dist_mpi.c)
  target_link_libraries(penumbra-mpi-skew PRIVATE penumbra_reference penumbra_cli penumbra_internal MPI::MPI_C PkgConfig::JANSSON)
  target_compile_definitions(penumbra-mpi-skew PRIVATE PN_VERSION="${PROJECT_VERSION}" PN_MPI_TEST_VERSION_SUFFIX="-skew")
  add_test(NAME mpi_identity COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi_identity.sh
           $<TARGET_FILE_DIR:penumbra> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  add_test(NAME mpi_faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi_faults.sh
           $<TARGET_FILE_DIR:penumbra> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:penumbra-mpi-skew>)
  set_tests_properties(mpi_identity mpi_faults PROPERTIES LABELS "mpi" TIMEOUT 300)
  # mpi_faults runs 3 ranks on the 2 cores: not beside the other MPI test.
  set_tests_properties(mpi_faults PROPERTIES RUN_SERIAL ON)
else()
  pn_missing_dependency_test(mpi_identity "${PN_MPI_NEEDS}" LABELS "mpi")
  pn_missing_dependency_test(mpi_faults "${PN_MPI_NEEDS}" LABELS "mpi")
endif()

# penumbra validate under mpirun (tools/validate/pnvalidate/distribute.py, python3-mpi4py).
if(TARGET penumbra-mpi AND PN_HAVE_MPI4PY)
  add_test(NAME mpi_validate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi_validate.sh
           $<TARGET_FILE_DIR:penumbra> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_validate PROPERTIES LABELS "mpi;validate" TIMEOUT 300 RUN_SERIAL ON)
elseif(NOT TARGET penumbra-mpi)
  pn_missing_dependency_test(mpi_validate "${PN_MPI_NEEDS}" LABELS "mpi;validate")
else()
  pn_missing_dependency_test(mpi_validate "python3-mpi4py (import mpi4py failed)" LABELS "mpi;validate")
endif()

# The scaling runs of docs/scaling.md (minutes; label mpi-scaling, left out of make check): fails
# when a run fails or a distributed output differs from the single process's.
if(TARGET penumbra-mpi)
  add_test(NAME mpi_scaling COMMAND sh -c "bash ${PROJECT_SOURCE_DIR}/tools/dev/measure/mpi_scaling.sh ${CMAKE_BINARY_DIR} soft_shadow reference > mpi_scaling.log 2>&1; cat mpi_scaling.log; ! grep -Eq 'DIFFERENT|failed' mpi_scaling.log && grep -q '4 ranks' mpi_scaling.log")
  set_tests_properties(mpi_scaling PROPERTIES LABELS "mpi-scaling" TIMEOUT 1800 RUN_SERIAL ON)
else()
  pn_missing_dependency_test(mpi_scaling "${PN_MPI_NEEDS}" LABELS "mpi-scaling")
endif()

# The command side of a distributed run with a fake two-rank pn_dist (every build, MPI or not).
pn_unit_test(test_dist SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_dist.c TIMEOUT 60)
