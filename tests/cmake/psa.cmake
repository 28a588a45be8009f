# Projected-solid-angle light sampling (src/lights/projected_solid_angle.c, src/integrators/integrator_psa.c).
pn_unit_test(test_psa SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_psa.c TIMEOUT 300)
# Mutation tests: the module rebuilt with a planted defect (1: the radial step ignores the
# cosine; 2: the horizon clip misplaces its vertex); the test binary passes only when its checks
# reject the defect (its main() counts the rejections).
foreach(m 1 2)
  pn_unit_test(test_psa_mutant_${m} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_psa.c
               ${PROJECT_SOURCE_DIR}/src/lights/projected_solid_angle.c TIMEOUT 300)
  target_compile_definitions(test_psa_mutant_${m} PRIVATE PN_PSA_MUTANT=${m})
endforeach()
