# The POV-Ray cross-check (tools/povray, docs/povray.md). Label povray: the exporter's unit test,
# the command-line contracts, every canonical scene in every form POV-Ray can express (64x64,
# a few seconds each, bands and configuration in tools/povray/bands/NAME.FORM.bands.json) and
# planted mistakes that the bands must catch. Label povray-full: the stated accuracy of the spotgrid
# form (~1e-3 relative at N = 64 away from edges) at 128x128. A missing povray is a skip
# (exit 77), never a pass.
pn_unit_test(test_pov_export SOURCES ${PROJECT_SOURCE_DIR}/tests/povray/test_pov_export.c
             LIBS pn_povray LABELS povray TIMEOUT 30)

set(PN_POV_DRIVER ${PROJECT_SOURCE_DIR}/tests/povray/pov_test.py)
set(PN_POV_WORK ${PROJECT_BINARY_DIR}/test-povray)

# pn_pov_test(NAME WHAT [ARGS ...] [LABELS ...] [TIMEOUT s])
function(pn_pov_test name what)
  cmake_parse_arguments(T "" "TIMEOUT" "ARGS;LABELS" ${ARGN})
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${PN_POV_DRIVER} ${what} --bin ${PROJECT_BINARY_DIR}/bin
                   --work ${PN_POV_WORK}/${name} ${T_ARGS})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS povray)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       SKIP_RETURN_CODE 77)
endfunction()

pn_pov_test(povray_cli cli)

# Every scene and form with a bands file.
file(GLOB PN_POV_BANDS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/povray/bands/*.bands.json)
foreach(b ${PN_POV_BANDS})
  get_filename_component(f ${b} NAME)
  string(REGEX MATCH "^([a-z_0-9]+)\\.([a-z-]+)\\.bands\\.json$" m ${f})
  if(m)
    set(scene ${CMAKE_MATCH_1})
    set(form ${CMAKE_MATCH_2})
    pn_pov_test(povray_${scene}_${form} case
                ARGS --scene ${PROJECT_SOURCE_DIR}/scenes/${scene}.json --form ${form})
  endif()
endforeach()

# Planted mistakes: each export is deliberately wrong and the comparison must fail.
set(PN_SS ${PROJECT_SOURCE_DIR}/scenes/soft_shadow.json)
pn_pov_test(povray_plant_colour_scale case
            ARGS --scene ${PN_SS} --form spotgrid --plant scale=1.002 --expect-fail brightness,median_rel)
pn_pov_test(povray_plant_spotgrid_no_light_cos case
            ARGS --scene ${PN_SS} --form spotgrid --plant no-light-cos
                 --expect-fail brightness,median_rel,p99_rel)
pn_pov_test(povray_plant_native_no_light_cos case
            ARGS --scene ${PN_SS} --form native-lambertian --plant no-light-cos
                 --expect-fail brightness,median_rel,p99_rel)
pn_pov_test(povray_plant_no_axis_scale case
            ARGS --scene ${PN_SS} --form native --plant no-axis-scale --expect-fail median_rel,p99_rel)
pn_pov_test(povray_plant_pixel_shift case
            ARGS --scene ${PROJECT_SOURCE_DIR}/scenes/cornell_box.json --form spotgrid
                 --plant pixel-shift=0.5 --expect-fail brightness,p99_rel)

# The claim, one threshold for all scenes (ctest -L povray-full; ~5 minutes).
set(PN_POV_CLAIM_SCENES)
foreach(s soft_shadow disk_triangle triangle_square sphere_horizon two_lights large_light_near
          cornell_box blinds)
  list(APPEND PN_POV_CLAIM_SCENES ${PROJECT_SOURCE_DIR}/scenes/${s}.json)
endforeach()
pn_pov_test(povray_claim_spotgrid_n64 claim
            ARGS --res 128 --grid 64 --max-brightness 1e-3 --max-median 1e-3 ${PN_POV_CLAIM_SCENES}
            LABELS povray-full TIMEOUT 3600)
