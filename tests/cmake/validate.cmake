# penumbra validate (docs/validate.md) and the golden references (tests/golden/README.md).
# Scripts run with /usr/bin/python3 (numpy, OpenImageIO, matplotlib); outputs go to
# build/tests/validate-work (the reference cache is shared there: validate-work/.penumbra-cache).
set(PN_VAL_PY /usr/bin/python3)
set(PN_VAL_WORK ${CMAKE_BINARY_DIR}/tests/validate-work)
set(PN_VAL_RUN ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/run_validate.py
    ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PN_VAL_WORK})
set(PN_GOLDEN_RUN ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/golden_check.py
    ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PN_VAL_WORK}/golden)

# The checkers themselves can fail: each must find problems planted in a broken input.
add_test(NAME validate_checkers_selftest
         COMMAND sh -c "${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/schema_check.py --self-test && ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/check_report.py --self-test")

# The quick budget on the soft-shadow scene: what `make check` runs as the CI validation
# (about a minute of CPU on 2 cores).
add_test(NAME validate_quick COMMAND ${PN_VAL_RUN} quick)
# Each planted bias fails and is named (scene / estimator / gate); 6 configurations each.
add_test(NAME validate_planted_scale COMMAND ${PN_VAL_RUN} planted-scale)
add_test(NAME validate_planted_region COMMAND ${PN_VAL_RUN} planted-region)
add_test(NAME validate_planted_cos COMMAND ${PN_VAL_RUN} planted-cos)
add_test(NAME validate_external COMMAND ${PN_VAL_RUN} external)
add_test(NAME validate_bad_input COMMAND ${PN_VAL_RUN} bad-input)
set_tests_properties(validate_checkers_selftest validate_quick validate_planted_scale
                     validate_planted_region validate_planted_cos validate_external validate_bad_input
                     PROPERTIES LABELS "validate")
set_tests_properties(validate_quick PROPERTIES TIMEOUT 900)
set_tests_properties(validate_planted_scale validate_planted_region validate_planted_cos
                     validate_external PROPERTIES TIMEOUT 300)

# Goldens: stored files well-formed; bit-exact, whatever changed (differing bits fail unless the
# same commit remakes them), and the exact check can fail; statistically the same; the mc power.
add_test(NAME golden_files COMMAND ${PN_GOLDEN_RUN} files)
add_test(NAME golden_exact COMMAND ${PN_GOLDEN_RUN} exact)
add_test(NAME golden_exact_detects COMMAND ${PN_GOLDEN_RUN} exact-detects)
add_test(NAME golden_mc COMMAND ${PN_GOLDEN_RUN} mc)
add_test(NAME golden_mc_power COMMAND ${PN_GOLDEN_RUN} mc-power)
set_tests_properties(golden_files golden_exact golden_exact_detects golden_mc golden_mc_power PROPERTIES LABELS "validate;golden")

# The full budget: every canonical scene x every estimator (label full; `ctest -L full`).
add_test(NAME validate_full COMMAND ${PN_VAL_RUN} full)
set_tests_properties(validate_full PROPERTIES LABELS "validate;full" TIMEOUT 3600)

# The variance of `render --replicates K` is calibrated for every pattern (RMS of probe z in
# [0.8, 1.25]) and the render's own stderr of a stratified pattern is not (negative controls).
add_test(NAME replicates_calibration
         COMMAND ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/replicates_calibration.py
                 ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PN_VAL_WORK}/replicates)
set_tests_properties(replicates_calibration PROPERTIES LABELS "validate" TIMEOUT 120)

# `penumbra reference --classes`: the class of every pixel agrees with the exact values and with
# the soft-shadow scene's geometry; refused for probes and as a duplicate output.
add_test(NAME reference_classes
         COMMAND ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tests/validate/reference_classes.py
                 ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PN_VAL_WORK}/reference-classes)
set_tests_properties(reference_classes PROPERTIES LABELS "validate;reference" TIMEOUT 300)

# validate --image refuses integer / non-linear pixels and a size that is not the film's.
add_test(NAME validate_inputs COMMAND ${PN_VAL_RUN} inputs)
set_tests_properties(validate_inputs PROPERTIES LABELS "validate" TIMEOUT 300)
# The quick budget over every canonical scene: .ci/run runs it after `make check` (label
# validate-all, ~8 CPU-minutes); at seed offsets 1000 and 2000 under the label full.
add_test(NAME validate_quick_all COMMAND ${PN_VAL_RUN} quick-all)
set_tests_properties(validate_quick_all PROPERTIES LABELS "validate;validate-all" TIMEOUT 3600)
add_test(NAME validate_quick_offsets COMMAND ${PN_VAL_RUN} offsets)
set_tests_properties(validate_quick_offsets PROPERTIES LABELS "validate;full" TIMEOUT 7200)

# The measured per-gate false-alarm rate over ~1000 unbiased comparisons of every estimator x
# pattern class (tools/dev/false_alarms.py; docs/validate.md "False-alarm rate"): label
# falsealarm, left out of make check (~15 CPU-minutes).
add_test(NAME false_alarms
         COMMAND ${PN_VAL_PY} ${PROJECT_SOURCE_DIR}/tools/dev/false_alarms.py
                 ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/false-alarms)
set_tests_properties(false_alarms PROPERTIES LABELS "validate;falsealarm" TIMEOUT 7200)
# The full budget at ten disjoint seed offsets (label full; about ten full runs of CPU).
add_test(NAME validate_full_offsets COMMAND ${PN_VAL_RUN} full-offsets)
set_tests_properties(validate_full_offsets PROPERTIES LABELS "validate;full" TIMEOUT 21600)
