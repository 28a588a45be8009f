# tests/CMakeLists.txt - the cmocka unit-test helper and the per-area test fragments of tests/cmake/.
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# Test support: the chi-square kit of the warp and light-sampler tests (support/chi2.h). It
# ships with the tests, not in the core.
add_library(pn_test_support STATIC support/chi2.c)
target_include_directories(pn_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(pn_test_support PUBLIC penumbra_core)

# pn_unit_test(NAME SOURCES... [LABELS l1 l2] [LIBS lib...]): a cmocka test executable
# registered with ctest as NAME.
function(pn_unit_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  # White-box unit tests: the core with its internal headers (src/<layer>/*.h).
  target_link_libraries(${name} PRIVATE penumbra_core penumbra_internal pn_test_support PkgConfig::CMOCKA ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    PN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set(labels unit ${T_LABELS})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}")
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()

# Each area of the project owns one file in tests/cmake/ that adds its tests.
file(GLOB PN_TEST_FRAGMENTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake)
list(SORT PN_TEST_FRAGMENTS)
foreach(f ${PN_TEST_FRAGMENTS})
  include(${f})
endforeach()
