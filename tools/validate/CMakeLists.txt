# penumbra-validate: the validation driver (docs/validate.md). A /usr/bin/python3
# program: it only runs our executables (render, reference, compare, pov), reads their outputs
# with OpenImageIO's Python binding and writes the report with matplotlib plots. The package is
# copied next to the binaries so a build directory is self-contained; the script finds the
# other executables in its own directory.
file(GLOB PN_VALIDATE_PY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pnvalidate/*.py)
set(PN_VALIDATE_LIB ${CMAKE_BINARY_DIR}/lib/pnvalidate)
set(PN_VALIDATE_COPIES "")
foreach(f ${PN_VALIDATE_PY})
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${PN_VALIDATE_LIB}/${n}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${PN_VALIDATE_LIB}/${n}
                     DEPENDS ${f} VERBATIM)
  list(APPEND PN_VALIDATE_COPIES ${PN_VALIDATE_LIB}/${n})
endforeach()
configure_file(penumbra-validate.in ${CMAKE_BINARY_DIR}/bin/penumbra-validate @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)
add_custom_target(penumbra-validate ALL DEPENDS ${PN_VALIDATE_COPIES})
