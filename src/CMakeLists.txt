# penumbra_core: every C module except the CLI entry point. One module per concept; each
# module is a .c with its public .h, so new modules only need to be dropped in here.
file(GLOB PN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM PN_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c)
# One function for the release core and the test-hooks core (below): the same sources and
# libraries.
function(pn_add_core name)
  add_library(${name} STATIC ${PN_CORE_SOURCES})
  # OpenEXRCore is the C API; the pkg-config module also names the C++ libraries, which the
  # core does not use, so link only the C library.
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${OPENEXR_INCLUDE_DIRS})
  target_link_libraries(${name} PUBLIC PkgConfig::JANSSON PkgConfig::PNG OpenEXRCore-3_1 Threads::Threads m)
  if(embree_FOUND)
    target_compile_definitions(${name} PRIVATE PN_HAVE_EMBREE=1)
    target_link_libraries(${name} PUBLIC embree)
  endif()
endfunction()
pn_add_core(penumbra_core)
# sa_block.c's loops take square roots, which GCC vectorises only without errno handling (the
# results are the same IEEE square roots; nothing in penumbra reads errno after libm calls).
set_source_files_properties(sa_block.c PROPERTIES COMPILE_OPTIONS -fno-math-errno)

add_executable(penumbra main.c)
target_link_libraries(penumbra PRIVATE penumbra_core)
set_target_properties(penumbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The test-hooks build (defect.h): a second copy of the core and the CLI compiled with
# PN_TEST_DEFECTS, as build/test-hooks/bin/penumbra beside links to the release siblings (so
# `build/test-hooks/bin/penumbra validate` renders with it). Only there does PENUMBRA_TEST_DEFECT
# plant a defect; the release core and CLI above contain no defect code.
option(PN_TEST_HOOKS "Also build the test-hooks CLI build/test-hooks/bin/penumbra (planted defects)" ON)
if(PN_TEST_HOOKS)
  pn_add_core(penumbra_core_test_hooks)
  target_compile_definitions(penumbra_core_test_hooks PUBLIC PN_TEST_DEFECTS=1)
  # What other directories add to penumbra_core (the generated Sobol table, tools/gen_sobol).
  target_include_directories(penumbra_core_test_hooks PRIVATE $<TARGET_PROPERTY:penumbra_core,INCLUDE_DIRECTORIES>)
  add_dependencies(penumbra_core_test_hooks penumbra_core)
  set(PN_TH_BIN ${CMAKE_BINARY_DIR}/test-hooks/bin)
  add_executable(penumbra_test_hooks main.c)
  target_link_libraries(penumbra_test_hooks PRIVATE penumbra_core_test_hooks)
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
