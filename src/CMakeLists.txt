# src/ - libpenumbra's core (penumbra_core), the command-line layer (penumbra_cli) and the
# `penumbra` program. docs/architecture.md draws the layers.
#
#   include/penumbra/<layer>/*.h   the public API: the only headers other programs include
#   <layer>/*.c, <layer>/*.h       the implementation and its internal headers
#   cli/                           option parsing and the render command (not in the core)
#
# Layers, lowest first; a module includes only its own and lower layers:
#   util  sampling  image  scene  geometry  lights  integrators  render  testing
set(PN_LAYERS util sampling image scene geometry lights integrators render testing)
set(PN_CORE_SOURCES)
foreach(layer ${PN_LAYERS})
  file(GLOB s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.c)
  list(APPEND PN_CORE_SOURCES ${s})
endforeach()
# A build without Embree compiles the stub of the Embree back-end instead of the back-end.
if(embree_FOUND)
  list(REMOVE_ITEM PN_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/geometry/visibility_embree_stub.c)
else()
  list(REMOVE_ITEM PN_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/geometry/visibility_embree.c)
endif()
set(PN_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli.c ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_memory.c
                   ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_exec.c ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_render.c
                   ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_test_defects.c)

# The internal headers, for white-box unit tests only (tests/cmake/*.cmake say which).
add_library(penumbra_internal INTERFACE)
target_include_directories(penumbra_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# One function for the release core and the test-hooks core (below): the same sources and
# libraries.
function(pn_add_core name)
  add_library(${name} STATIC ${PN_CORE_SOURCES})
  # OpenEXRCore is the C API; the pkg-config module also names the C++ libraries, which the
  # core does not use, so link only the C library.
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${OPENEXR_INCLUDE_DIRS}
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC PkgConfig::JANSSON PkgConfig::PNG OpenEXRCore-3_1 Threads::Threads m)
  if(embree_FOUND)
    target_link_libraries(${name} PUBLIC embree)
  endif()
endfunction()
# penumbra_cli: strict option values, sibling executables and the render command, shared by
# every penumbra program (penumbra, penumbra-reference, penumbra-compare, penumbra-pov, ...).
function(pn_add_cli name core)
  add_library(${name} STATIC ${PN_CLI_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${core})
endfunction()
pn_add_core(penumbra_core)
pn_add_cli(penumbra_cli penumbra_core)
# sa_block.c's loops take square roots, which GCC vectorises only without errno handling (the
# results are the same IEEE square roots; nothing in penumbra reads errno after libm calls).
set_source_files_properties(lights/sa_block.c PROPERTIES COMPILE_OPTIONS -fno-math-errno)

add_executable(penumbra cli/main.c)
target_include_directories(penumbra PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(penumbra PRIVATE penumbra_cli)
set_target_properties(penumbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The test-hooks build (testing/defect.h): a second copy of the core and the CLI compiled with
# PN_TEST_DEFECTS, as build/test-hooks/bin/penumbra beside links to the release siblings (so
# `build/test-hooks/bin/penumbra validate` renders with it). Only there does PENUMBRA_TEST_DEFECT
# plant a defect; the release core and CLI above contain no defect code.
option(PN_TEST_HOOKS "Also build the test-hooks CLI build/test-hooks/bin/penumbra (planted defects)" ON)
if(PN_TEST_HOOKS)
  pn_add_core(penumbra_core_test_hooks)
  target_compile_definitions(penumbra_core_test_hooks PUBLIC PN_TEST_DEFECTS=1)
  # What other directories add to penumbra_core (the generated Sobol table, tools/dev/gen_sobol).
  target_include_directories(penumbra_core_test_hooks PRIVATE $<TARGET_PROPERTY:penumbra_core,INCLUDE_DIRECTORIES>)
  add_dependencies(penumbra_core_test_hooks penumbra_core)
  pn_add_cli(penumbra_cli_test_hooks penumbra_core_test_hooks)
  set(PN_TH_BIN ${CMAKE_BINARY_DIR}/test-hooks/bin)
  add_executable(penumbra_test_hooks cli/main.c)
  target_include_directories(penumbra_test_hooks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(penumbra_test_hooks PRIVATE penumbra_cli_test_hooks)
  set_target_properties(penumbra_test_hooks PROPERTIES OUTPUT_NAME penumbra RUNTIME_OUTPUT_DIRECTORY ${PN_TH_BIN})
  configure_file(${PROJECT_SOURCE_DIR}/tools/validate/penumbra-validate.in ${PN_TH_BIN}/penumbra-validate @ONLY
                 FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                  WORLD_READ WORLD_EXECUTE)
  add_custom_target(penumbra_test_hooks_links ALL
    COMMAND ${CMAKE_COMMAND} -E create_symlink ../lib ${CMAKE_BINARY_DIR}/test-hooks/lib
    COMMAND ${CMAKE_COMMAND} -E create_symlink ../../bin/penumbra-reference ${PN_TH_BIN}/penumbra-reference
    COMMAND ${CMAKE_COMMAND} -E create_symlink ../../bin/penumbra-compare ${PN_TH_BIN}/penumbra-compare
    COMMAND ${CMAKE_COMMAND} -E create_symlink ../../bin/penumbra-export-pov ${PN_TH_BIN}/penumbra-export-pov
    COMMAND ${CMAKE_COMMAND} -E create_symlink ../../bin/penumbra-pov ${PN_TH_BIN}/penumbra-pov
    DEPENDS penumbra_test_hooks VERBATIM)
endif()
