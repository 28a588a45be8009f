# gen_sobol: the Sobol direction numbers are generated at build time (never committed) from the
# Joe-Kuo table that Debian's python3-scipy ships, into ${PN_GENERATED_DIR}/pn_sobol_table.h
# (compiled into penumbra_core by src/sampling/lowdisc.c) and pn_sobol_expected.h (scipy's own points, for
# tests/unit/test_lowdisc.c). The generator needs /usr/bin/python3 with numpy (scipy optional:
# it cross-checks the table and writes the test oracle).
set(PN_GENERATED_DIR ${PROJECT_BINARY_DIR}/generated)
set(PN_SOBOL_NPZ "/usr/lib/python3/dist-packages/scipy/stats/_sobol_direction_numbers.npz"
    CACHE FILEPATH "Joe-Kuo Sobol direction numbers as shipped by python3-scipy")
set(PN_SOBOL_DIMS 1024 CACHE STRING "Sobol dimensions compiled into penumbra_core")
find_program(PN_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT PN_SYSTEM_PYTHON3)
  message(FATAL_ERROR "gen_sobol: /usr/bin/python3 (with numpy) is needed to generate the Sobol table")
endif()
if(NOT EXISTS ${PN_SOBOL_NPZ})
  message(FATAL_ERROR "gen_sobol: ${PN_SOBOL_NPZ} not found (install python3-scipy, or set PN_SOBOL_NPZ)")
endif()

add_custom_command(
  OUTPUT ${PN_GENERATED_DIR}/pn_sobol_table.h ${PN_GENERATED_DIR}/pn_sobol_expected.h
  COMMAND ${PN_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_sobol.py
          --npz ${PN_SOBOL_NPZ} --dims ${PN_SOBOL_DIMS} --out ${PN_GENERATED_DIR}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_sobol.py ${PN_SOBOL_NPZ}
  COMMENT "Generating Sobol direction numbers (Joe-Kuo, from python3-scipy)"
  VERBATIM)
add_custom_target(pn_sobol_table DEPENDS ${PN_GENERATED_DIR}/pn_sobol_table.h
                                         ${PN_GENERATED_DIR}/pn_sobol_expected.h)
# penumbra_core is defined in src/; CMake >= 3.13 lets this directory add to it.
target_include_directories(penumbra_core PRIVATE ${PN_GENERATED_DIR})
add_dependencies(penumbra_core pn_sobol_table)
