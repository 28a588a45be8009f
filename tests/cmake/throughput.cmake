# The batched shadow-sample kernel: block-size independence, fan visibility, lanes.
# test_throughput_b24 compiles its own copies of the block kernels with PN_BLOCK=24; their
# objects come before the library on the link line, so the library's members with the same
# symbols are never pulled in. It only dumps renders; test_throughput compares them bit for bit.
add_executable(test_throughput_b24 ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_throughput.c
               ${PROJECT_SOURCE_DIR}/src/integrators/integrator_area.c ${PROJECT_SOURCE_DIR}/src/geometry/shadow_block.c)
target_compile_definitions(test_throughput_b24 PRIVATE PN_BLOCK=24 PN_TP_DUMP)
target_link_libraries(test_throughput_b24 PRIVATE penumbra_core penumbra_internal)
pn_unit_test(test_throughput SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_throughput.c TIMEOUT 60)
target_compile_definitions(test_throughput PRIVATE PN_B24_BIN="$<TARGET_FILE:test_throughput_b24>")
add_dependencies(test_throughput test_throughput_b24)
# The bench's Embree baseline estimates what penumbra does (tests/cli/test_baseline_agrees.sh).
if(TARGET penumbra-embree-baseline)
  add_test(NAME bench_baseline_agrees COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_baseline_agrees.sh
           $<TARGET_FILE:penumbra-embree-baseline> $<TARGET_FILE:penumbra-reference> $<TARGET_FILE:penumbra>
           ${PROJECT_SOURCE_DIR})
  set_tests_properties(bench_baseline_agrees PROPERTIES LABELS "cli;statistical" TIMEOUT 120)
else()
  pn_missing_dependency_test(bench_baseline_agrees "Embree 3 (libembree-dev: no penumbra-embree-baseline)"
                             LABELS "cli;statistical")
endif()
