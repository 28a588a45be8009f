# Solid-angle light samplers and low-discrepancy sequences (src/lights: solid_angle,
# spherical_triangle, spherical_rect, disk_solid_angle; src/sampling/lowdisc.c; tools/dev/gen_sobol).
pn_unit_test(test_lowdisc SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_lowdisc.c TIMEOUT 60)
# The scipy oracle for the unscrambled Sobol points is generated with the table.
target_include_directories(test_lowdisc PRIVATE ${PROJECT_BINARY_DIR}/generated)
add_dependencies(test_lowdisc pn_sobol_table)
pn_unit_test(test_solid_angle_forms SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_solid_angle_forms.c TIMEOUT 60)
pn_unit_test(test_solid_angle SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_solid_angle.c TIMEOUT 120)
# The same tests with 10x the chi-square samples, finer cells, and every configuration both in
# the canonical frame and moved: label `full` (not in `make check`).
pn_unit_test(test_solid_angle_full SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_solid_angle.c
             LABELS full TIMEOUT 1800)
target_compile_definitions(test_solid_angle_full PRIVATE PN_SA_FULL=1)
# The same tests with every sample of the supported lights drawn by the block sampler
# (src/lights/sa_block.c), compared with the scalar one sample by sample.
pn_unit_test(test_solid_angle_block SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_solid_angle.c TIMEOUT 120)
target_compile_definitions(test_solid_angle_block PRIVATE PN_SA_TEST_BLOCK=1)
# The solid-angle estimator's per-shading-point switch to the area kernel (src/integrators/integrator_sa.c):
# dispatch against brute-force Jacobian ratios, agreement with pure solid-angle sampling, mutants.
pn_unit_test(test_area_switch_point SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_area_switch_point.c TIMEOUT 120)
