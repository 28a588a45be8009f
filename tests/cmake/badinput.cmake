# The bad-input table (docs/hardening.md): tests/badinput/cases.toml lists one class of
# bad input per case (files, command, exit status, message regex); run_badinput.py runs them on
# the built binaries (render; reference and compare when built) and prints "N passed, M failed".
find_program(PN_BADINPUT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PN_BADINPUT_PYTHON)
  add_test(NAME badinput
           COMMAND ${PN_BADINPUT_PYTHON} ${PROJECT_SOURCE_DIR}/tests/badinput/run_badinput.py
                   --bin ${CMAKE_BINARY_DIR}/bin --src ${PROJECT_SOURCE_DIR})
  # A case whose `requires` binary is not built makes the run a skip (77), or a failure with CI=true.
  set_tests_properties(badinput PROPERTIES LABELS "cli;badinput" TIMEOUT 600 SKIP_RETURN_CODE 77)
else()
  pn_missing_dependency_test(badinput "python3 (/usr/bin/python3)" LABELS "cli;badinput")
endif()
