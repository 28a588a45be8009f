# The analytic reference: exact irradiance with CGAL-exact visibility.
#
# The closed forms, the scene walk and the CLI are C11 (reference/*.c); C++17 is used only for the
# CGAL Boolean operations, in vis_poly.cpp and vis_circle.cpp behind pn_visibility.h. Each CGAL
# translation unit takes minutes to compile here, so CGAL stays in these two files (build them
# with -j1 or -j2 at most on this 2-core machine).
enable_language(CXX)
find_package(CGAL CONFIG REQUIRED)

file(GLOB PN_REF_C_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM PN_REF_C_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c)

add_library(penumbra_visibility STATIC vis_poly.cpp vis_circle.cpp)
set_target_properties(penumbra_visibility PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                      CXX_EXTENSIONS OFF)
# -O2 with assertions compiled out (CGAL checks preconditions otherwise, ~2x slower).
target_compile_options(penumbra_visibility PRIVATE -O2)
target_compile_definitions(penumbra_visibility PRIVATE NDEBUG CGAL_NDEBUG)
target_include_directories(penumbra_visibility PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(PENUMBRA_SANITIZE)
  # CGAL's arrangements hand out their DCEL records static_cast to derived handle types that add
  # no data (Arrangement_2_iterators.h): formally a bad downcast, which UBSan's vptr check
  # reports, harmless in practice and inside CGAL. The check is off for these two files only.
  target_compile_options(penumbra_visibility PRIVATE -fno-sanitize=vptr)
endif()
# PRIVATE: CGAL's C++ compile features must not reach the C targets that link this library
# (static linking still carries GMP/MPFR along as link-only dependencies).
# The C programs linking this are linked by the C driver (the directories they live in do not
# enable C++), so the C++ runtime is named explicitly.
target_link_libraries(penumbra_visibility PUBLIC penumbra_core stdc++ PRIVATE CGAL::CGAL)

add_library(penumbra_reference STATIC ${PN_REF_C_SOURCES})
target_include_directories(penumbra_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(penumbra_reference PUBLIC penumbra_visibility penumbra_cli m)

# `penumbra reference ...` execs this binary from the directory of `penumbra`.
add_executable(penumbra-reference main.c)
target_link_libraries(penumbra-reference PRIVATE penumbra_reference PkgConfig::JANSSON)
set_target_properties(penumbra-reference PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
