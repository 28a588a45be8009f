# POV-Ray cross-check (docs/povray.md): the exporter, the POV-Ray runner and the
# shadow-class mask, all C11 on penumbra_core (our loader, camera, world, EXR writer).
add_library(pn_povray STATIC pov_cells.c pov_writer.c pov_cli.c)
target_include_directories(pn_povray PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pn_povray PUBLIC penumbra_cli m)

add_executable(penumbra-export-pov export_main.c)
target_link_libraries(penumbra-export-pov PRIVATE pn_povray)

add_executable(penumbra-pov pov_run.c)
target_link_libraries(penumbra-pov PRIVATE pn_povray pn_peer PkgConfig::JANSSON)

add_executable(penumbra-pov-mask pov_mask.c)
target_link_libraries(penumbra-pov-mask PRIVATE pn_povray)

set_target_properties(penumbra-export-pov penumbra-pov penumbra-pov-mask PROPERTIES
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
