# penumbra_core: every C module except the CLI entry point. One module per concept; each
# module is a .c with its public .h, so new modules only need to be dropped in here.
file(GLOB PN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM PN_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c)
add_library(penumbra_core STATIC ${PN_CORE_SOURCES})
target_include_directories(penumbra_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# OpenEXRCore is the C API; the pkg-config module also names the C++ libraries, which the
# core does not use, so link only the C library.
target_include_directories(penumbra_core PUBLIC ${OPENEXR_INCLUDE_DIRS})
target_link_libraries(penumbra_core PUBLIC PkgConfig::JANSSON PkgConfig::PNG OpenEXRCore-3_1
                      Threads::Threads m)
# sa_block.c's loops take square roots, which GCC vectorises only without errno handling (the
# results are the same IEEE square roots; nothing in penumbra reads errno after libm calls).
set_source_files_properties(sa_block.c PROPERTIES COMPILE_OPTIONS -fno-math-errno)

if(embree_FOUND)
  target_compile_definitions(penumbra_core PRIVATE PN_HAVE_EMBREE=1)
  target_link_libraries(penumbra_core PUBLIC embree)
endif()

add_executable(penumbra main.c)
target_link_libraries(penumbra PRIVATE penumbra_core)
set_target_properties(penumbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
