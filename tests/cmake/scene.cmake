# The scene loader, the probe reader and the canonical scenes (src/scene: scene.c, scene_json.c, probes.c;
# scenes/, tools/dev/gen_scenes.py).
pn_unit_test(test_scene SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_scene.c TIMEOUT 60)
pn_unit_test(test_scene_errors SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_scene_errors.c
             TIMEOUT 30)
pn_unit_test(test_probes SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_probes.c TIMEOUT 30)
# The checked-in scenes are exactly what their generator makes (no hand edits drift in).
find_program(PN_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PN_SYSTEM_PYTHON)
  add_test(NAME scenes_generated
           COMMAND ${PN_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/dev/gen_scenes.py --check)
  set_tests_properties(scenes_generated PROPERTIES LABELS "unit" TIMEOUT 60)
else()
  pn_missing_dependency_test(scenes_generated "python3 (/usr/bin/python3)" LABELS "unit")
endif()
