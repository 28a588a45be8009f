# Image files and crash-safe outputs (src/image, atomic_file, exr_io, png_io).
pn_unit_test(test_image_io SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_image_io.c TIMEOUT 60 SKIPPABLE)
# Cross-check against OpenImageIO's reader (the C++ OpenEXR library) through oiiotool; without
# it that case is skipped and so is the test (exit 77; a failure with CI=true).
find_program(PN_OIIOTOOL oiiotool)
if(PN_OIIOTOOL)
  target_compile_definitions(test_image_io PRIVATE PN_OIIOTOOL="${PN_OIIOTOOL}")
endif()
pn_unit_test(test_atomic_file SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_atomic_file.c
             TIMEOUT 60)
