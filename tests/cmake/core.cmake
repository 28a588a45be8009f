# Geometry, integrator, threads and render loop (src/geometry: camera, intersect, bvh, world;
# src/integrators/integrator.c, src/util/threads.c, src/render/render.c).
pn_unit_test(test_geometry SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_geometry.c TIMEOUT 60)
pn_unit_test(test_render SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_render.c TIMEOUT 120)
pn_unit_test(test_threads SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_threads.c TIMEOUT 30)
add_test(NAME cli_render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_render_cli.sh $<TARGET_FILE:penumbra> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_render PROPERTIES LABELS "cli" TIMEOUT 120 SKIP_RETURN_CODE 77)
add_test(NAME estimators_agree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_estimators_agree.sh $<TARGET_FILE:penumbra> ${PROJECT_SOURCE_DIR})
set_tests_properties(estimators_agree PROPERTIES LABELS "cli;statistical" TIMEOUT 600)
