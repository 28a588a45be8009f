# tests/CMakeLists.txt - the cmocka unit-test helper and the per-area test fragments of tests/cmake/.
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# Test support: the chi-square kit of the warp and light-sampler tests (support/chi2.h). It
# ships with the tests, not in the core.
add_library(pn_test_support STATIC support/chi2.c)
target_include_directories(pn_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(pn_test_support PUBLIC penumbra_core)

# Skips (tests/README.md, "Skips and CI"): a test whose dependency is missing exits 77, which
# its SKIP_RETURN_CODE makes ctest report as Skipped (never Passed), after one line naming the
# dependency; with CI=true it fails instead (support/pn_skip.sh, pn_skip.h, pn_skip.py). A test
# is registered whatever is installed: when its dependency is missing at configure time, this
# stand-in of the same name and labels says what it lacks and skips (or fails under CI=true).
set(PN_SKIP_SH ${CMAKE_CURRENT_SOURCE_DIR}/support/pn_skip.sh)
# pn_missing_dependency_test(NAME WHAT [LABELS l1 l2])
function(pn_missing_dependency_test name what)
  cmake_parse_arguments(T "" "" "LABELS" ${ARGN})
  add_test(NAME ${name} COMMAND sh ${PN_SKIP_SH} ${name} "${what}")
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 10)
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
  message(STATUS "${name}: missing ${what}: registered as a skip (a failure with CI=true)")
endfunction()

# pn_unit_test(NAME SOURCES... [LABELS l1 l2] [LIBS lib...] [SKIPPABLE]): a cmocka test
# executable registered with ctest as NAME. SKIPPABLE: its main() returns pn_skip_exit()
# (support/pn_skip.h), whose 77 ctest reports as Skipped.
function(pn_unit_test name)
  cmake_parse_arguments(T "SKIPPABLE" "TIMEOUT" "SOURCES;LABELS;LIBS" ${ARGN})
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
  if(T_SKIPPABLE)
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endfunction()

# Each area of the project owns one file in tests/cmake/ that adds its tests.
file(GLOB PN_TEST_FRAGMENTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake)
list(SORT PN_TEST_FRAGMENTS)
foreach(f ${PN_TEST_FRAGMENTS})
  include(${f})
endforeach()
