# The Blender Cycles peer (tools/cycles, docs/cycles.md). Label cycles (part of make check):
# the exporter's output per light type read back (no Blender), the command-line contracts,
# camera-visible emitters of radiance 1, calibration against the closed form (square light,
# 32x32, 8 seeds in one Blender process) and the planted 1 % lamp-power error that the gates
# must catch. Label cycles-full: every light type's calibration and every canonical scene
# Cycles can express. A missing Blender is a skip (exit 77), and a failure with CI=true.
# Statistical cases use fixed seeds (the same seeds give bit-identical Cycles images), so each
# outcome repeats exactly; for unbiased renders compare's default gates (alpha 0.01 global and
# block_max, 1e-3 chi-square) give a false-alarm rate of about 2 % per case over seed choices,
# and the seeds used here were not selected for passing (1-8, 101-108 for the planted error).
set(PN_CYC_DRIVER ${PROJECT_SOURCE_DIR}/tests/cycles/cycles_test.py)
set(PN_CYC_WORK ${PROJECT_BINARY_DIR}/test-cycles)
set(PN_CYC_T ${PROJECT_SOURCE_DIR}/tests/cycles)

# pn_cyc_test(NAME WHAT [ARGS ...] [LABELS ...] [TIMEOUT s])
function(pn_cyc_test name what)
  cmake_parse_arguments(T "" "TIMEOUT" "ARGS;LABELS" ${ARGN})
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${PN_CYC_DRIVER} ${what} --bin ${PROJECT_BINARY_DIR}/bin
                   --work ${PN_CYC_WORK}/${name} ${T_ARGS})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS cycles)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       SKIP_RETURN_CODE 77)
endfunction()

pn_cyc_test(cycles_export export TIMEOUT 60)
pn_cyc_test(cycles_cli cli TIMEOUT 60)
pn_cyc_test(cycles_emitters emitters ARGS --scene ${PN_CYC_T}/emitters_seen.json)
pn_cyc_test(cycles_calib_square case ARGS --scene ${PN_CYC_T}/calib_square.json --res 32 --spp 16)
pn_cyc_test(cycles_plant_power case
            ARGS --scene ${PN_CYC_T}/calib_square.json --res 32 --spp 16 --seed 101
                 --plant 1.01 --expect-fail global)

# cycles-full: the other light types' closed forms and the canonical scenes at 64x64.
foreach(t disk triangle)
  pn_cyc_test(cycles_calib_${t} case ARGS --scene ${PN_CYC_T}/calib_${t}.json --res 32 --spp 16
              LABELS cycles-full)
endforeach()
foreach(s soft_shadow disk_triangle triangle_square two_lights large_light_near blinds)
  pn_cyc_test(cycles_scene_${s} case ARGS --scene ${PROJECT_SOURCE_DIR}/scenes/${s}.json --res 64 --spp 64
              LABELS cycles-full TIMEOUT 900)
endforeach()
# The same emissive triangles at half scale: Cycles samples them by area, and they are unbiased.
foreach(t triangle square_mesh)
  pn_cyc_test(cycles_calib_${t}_half_scale case ARGS --scene ${PN_CYC_T}/calib_${t}_half_scale.json --res 32
              --spp 64 LABELS cycles-full)
endforeach()
# Findings (docs/cycles.md): Cycles' deviations from the exact reference, which these tests keep
# showing (each passes only while the named gates fail). An emissive mesh of two triangles is
# 0.1 % dark (solid-angle sampling of triangle lights); the Cornell box's emitter and shadow edges fail the block
# chi-square (pixel-filter samples half a pixel off).
pn_cyc_test(cycles_finding_skewed_mesh case ARGS --scene ${PN_CYC_T}/calib_skewed.json --res 32 --spp 64
            --expect-fail global LABELS cycles-full)
pn_cyc_test(cycles_finding_square_mesh case ARGS --scene ${PN_CYC_T}/calib_square_mesh.json --res 32 --spp 64
            --expect-fail global LABELS cycles-full)
pn_cyc_test(cycles_finding_cornell_edges case ARGS --scene ${PROJECT_SOURCE_DIR}/scenes/cornell_box.json
            --res 64 --spp 64 --expect-fail block_chi2 LABELS cycles-full TIMEOUT 900)

# penumbra validate --peers cycles: the peer table, and the planted 1 % lamp-power error caught.
pn_cyc_test(cycles_validate validate ARGS --scene ${PROJECT_SOURCE_DIR}/scenes/soft_shadow.json --res 32)
