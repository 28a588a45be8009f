# penumbra-compare: image comparison with OpenImageIO (C++17) and calibrated gates (C11).
# `penumbra compare ...` runs this binary, so the render binary never links OpenImageIO
# (hundreds of shared libraries, ~0.5 s of start-up).
enable_language(CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

# find_package(OpenImageIO CONFIG) is broken on Debian 12 (missing opencv4 include path).
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

# The statistics: plain C, no image library, unit-tested and fuzzable on arrays. Normal,
# chi-square and Sidak come from the core's stats module (penumbra_core, plain C, no OIIO).
add_library(pn_compare_gates STATIC cmp_stats.c cmp_gates.c cmp_pov.c)
target_include_directories(pn_compare_gates PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pn_compare_gates PUBLIC penumbra_core m)

add_executable(penumbra-compare main.cpp cli.cpp image_io.cpp png_quiet.cpp report.cpp strip.cpp)
target_link_libraries(penumbra-compare PRIVATE pn_compare_gates PkgConfig::OIIO PkgConfig::JANSSON)
set_target_properties(penumbra-compare PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
