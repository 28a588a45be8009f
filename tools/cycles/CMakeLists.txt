# Blender Cycles peer (docs/cycles.md): the exporter (a Blender Python script) and the runner,
# C11 on penumbra_core. The Blender-side driver cycles_driver.py is compiled in as text.
set(PN_CYC_DRIVER ${CMAKE_CURRENT_SOURCE_DIR}/cycles_driver.py)
set(PN_CYC_DRIVER_C ${CMAKE_CURRENT_BINARY_DIR}/cyc_driver_text.c)
add_custom_command(OUTPUT ${PN_CYC_DRIVER_C}
                   COMMAND ${CMAKE_COMMAND} -DIN=${PN_CYC_DRIVER} -DOUT=${PN_CYC_DRIVER_C}
                           -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
                   DEPENDS ${PN_CYC_DRIVER} ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
                   COMMENT "Embedding cycles_driver.py")
add_library(pn_cycles STATIC cyc_writer.c cyc_cli.c ${PN_CYC_DRIVER_C})
target_include_directories(pn_cycles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pn_cycles PUBLIC penumbra_cli PkgConfig::JANSSON m)

add_executable(penumbra-export-cycles cyc_export_main.c)
target_link_libraries(penumbra-export-cycles PRIVATE pn_cycles)

add_executable(penumbra-cycles cyc_run.c)
target_link_libraries(penumbra-cycles PRIVATE pn_cycles pn_peer)

set_target_properties(penumbra-export-cycles penumbra-cycles PROPERTIES
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
