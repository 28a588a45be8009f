# The planted defects of the test-hooks build (src/include/penumbra/testing/defect.h) and validate's detection power
# (tools/dev/killtable.py, docs/validate.md "Detection power").
if(PN_TEST_HOOKS)
  # The switch exists in the test-hooks build only, and one cheap defect is killed (seconds).
  add_test(NAME defects_switch
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/cli/test_defects.py ${CMAKE_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/tests/defects-work)
  set_tests_properties(defects_switch PROPERTIES LABELS "defects;validate" TIMEOUT 300)
  # The kill table: every defect x the quick budget over every canonical scene (CPU-minutes per
  # defect; label killtable, left out of `make check`). Writes build/killtable/killtable.{json,md};
  # fails when a defect whose effect is >= 0.5 % (and > 5 stderr) is not killed.
  add_test(NAME killtable_quick
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/dev/killtable.py --build ${CMAKE_BINARY_DIR}
                   --require-kill 0.005)
  set_tests_properties(killtable_quick PROPERTIES LABELS "killtable" TIMEOUT 28800)
else()
  pn_missing_dependency_test(defects_switch "the test-hooks build (configure with -DPN_TEST_HOOKS=ON)"
                             LABELS "defects;validate")
  pn_missing_dependency_test(killtable_quick "the test-hooks build (configure with -DPN_TEST_HOOKS=ON)"
                             LABELS "killtable")
endif()
