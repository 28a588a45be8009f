# Tests of the analytic reference. Expected values come from published closed forms
# (Howell's catalogue) and independent quadrature, never from the code under test.
pn_unit_test(test_reference_forms SOURCES unit/test_reference_forms.c LIBS penumbra_reference
             LABELS reference TIMEOUT 60)
pn_unit_test(test_reference_vis SOURCES unit/test_reference_vis.c LIBS penumbra_reference
             LABELS reference TIMEOUT 120)
pn_unit_test(test_reference_scenes SOURCES unit/test_reference_scenes.c LIBS penumbra_reference
             LABELS reference TIMEOUT 300)
# The CLI tests run the executables: build them first.
add_dependencies(test_reference_scenes penumbra-reference penumbra)
# The same executable at full film sizes (every canonical scene, and soft_shadow at 512x512).
add_test(NAME test_reference_scenes_full COMMAND test_reference_scenes)
set_tests_properties(test_reference_scenes_full PROPERTIES LABELS "reference;full" TIMEOUT 1800
                     ENVIRONMENT "PN_REF_FULL=1")
