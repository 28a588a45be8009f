# Fuzzing (docs/hardening.md): the scene loader, the probe reader, the renderer's EXR
# reader and the comparison tool's OpenImageIO reader.
#
# Every build (any compiler) gets replay drivers, fuzz_replay_<target>: the target's code with a
# plain main() that runs it on files. The default suite replays the checked-in regression inputs
# (tests/fuzz/regressions/<target>/: every crash ever found) and the seed corpus with them, so a
# fixed crash stays fixed, also in the sanitizer build (tools/dev/sanitize.sh).
#
# The libFuzzer executables fuzz_<target> exist only in a clang build configured with
# -DPENUMBRA_FUZZ=ON; tools/dev/fuzz.sh makes one in build-fuzz/ and runs them.
set(PN_FUZZ_DIR ${PROJECT_SOURCE_DIR}/tests/fuzz)
option(PENUMBRA_FUZZ "Build the libFuzzer targets (clang only; tools/dev/fuzz.sh does it)" OFF)

# The OpenImageIO target compiles tools/compare/image_io.cpp into itself (read-only use of the
# comparison tool's sources), so it needs C++ and OpenImageIO.
enable_language(CXX)
pkg_check_modules(PN_FUZZ_OIIO IMPORTED_TARGET OpenImageIO)
set(PN_FUZZ_TARGETS scene probes exr)
if(PN_FUZZ_OIIO_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/tools/compare/image_io.cpp)
  list(APPEND PN_FUZZ_TARGETS oiio)
endif()

# pn_fuzz_target(EXE TARGET [EXTRA_SOURCES...]): an executable of one fuzz target's code.
function(pn_fuzz_target exe target)
  if(target STREQUAL "oiio")
    add_executable(${exe} ${PN_FUZZ_DIR}/fuzz_oiio.cpp ${PROJECT_SOURCE_DIR}/tools/compare/image_io.cpp
                   ${PROJECT_SOURCE_DIR}/tools/compare/png_quiet.cpp ${ARGN})
    set_target_properties(${exe} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
    target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/tools/compare)
    # penumbra_core for OpenEXRCore (image_io.cpp pre-checks EXR headers with it)
    target_link_libraries(${exe} PRIVATE PkgConfig::PN_FUZZ_OIIO penumbra_core)
    # WebP canvases beyond 64 Kpixel (256 x 256) refused by the header pre-check, not 4 Mpixel:
    # OpenImageIO decodes a WebP whole, ~0.24 us a pixel under ASan, and tiny inputs declaring
    # Mpixel canvases took most of the fuzzer's time. The product's limit is tested by
    # tests/badinput (rows 115 and 119); the pre-check's code path is the same.
    # Likewise every image beyond 64 Kpixel (256 x 256) is refused by the film-limit check, not
    # beyond 64 Mpixel: a tiny TIFF whose strips share one deflated strip decodes to tens of
    # Mpixel (~0.5 s a Mpixel under ASan). The product's limit is tested by tests/badinput.
    target_compile_definitions(${exe} PRIVATE PN_WEBP_MAX_PIXELS=65536 PN_MAX_READ_PIXELS=65536)
  else()
    add_executable(${exe} ${PN_FUZZ_DIR}/fuzz_${target}.c ${ARGN})
    target_link_libraries(${exe} PRIVATE penumbra_core)
  endif()
  target_include_directories(${exe} PRIVATE ${PN_FUZZ_DIR})
endfunction()

# Inputs replayed in the default suite, per target: the regressions and the seeds.
set(PN_FUZZ_INPUTS_scene ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/tests/data/scenes
    ${PN_FUZZ_DIR}/seeds/scene ${PN_FUZZ_DIR}/regressions/scene)
set(PN_FUZZ_INPUTS_probes ${PROJECT_SOURCE_DIR}/tests/data/probes ${PN_FUZZ_DIR}/seeds/probes
    ${PN_FUZZ_DIR}/regressions/probes)
set(PN_FUZZ_INPUTS_exr ${PN_FUZZ_DIR}/seeds/exr ${PN_FUZZ_DIR}/regressions/exr)
set(PN_FUZZ_INPUTS_oiio ${PN_FUZZ_DIR}/seeds/exr ${PN_FUZZ_DIR}/seeds/oiio
    ${PN_FUZZ_DIR}/regressions/oiio ${PN_FUZZ_DIR}/regressions/exr)

foreach(t ${PN_FUZZ_TARGETS})
  pn_fuzz_target(fuzz_replay_${t} ${t} ${PN_FUZZ_DIR}/replay_main.c)
  add_test(NAME fuzz_regressions_${t} COMMAND fuzz_replay_${t} ${PN_FUZZ_INPUTS_${t}})
  set_tests_properties(fuzz_regressions_${t} PROPERTIES LABELS "unit;fuzz-replay" TIMEOUT 120)
endforeach()

# The comparison tool reads pixels band by band in the file's own formats (memory grows with
# the data, not the declared size: fuzz_oiio); this test holds its values to OpenImageIO's own
# whole-image read, bit for bit, on every layout that path treats differently.
if(oiio IN_LIST PN_FUZZ_TARGETS)
  add_executable(read_agreement ${PN_FUZZ_DIR}/read_agreement.cpp ${PROJECT_SOURCE_DIR}/tools/compare/image_io.cpp
                 ${PROJECT_SOURCE_DIR}/tools/compare/png_quiet.cpp)
  set_target_properties(read_agreement PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_include_directories(read_agreement PRIVATE ${PROJECT_SOURCE_DIR}/tools/compare)
  target_link_libraries(read_agreement PRIVATE PkgConfig::PN_FUZZ_OIIO penumbra_core)
  add_test(NAME compare_read_agreement
           COMMAND bash ${PN_FUZZ_DIR}/read_agreement.sh $<TARGET_FILE:read_agreement>
                   ${PROJECT_BINARY_DIR}/read-agreement)
  set_tests_properties(compare_read_agreement PROPERTIES LABELS "unit;compare" TIMEOUT 120
                       SKIP_RETURN_CODE 77)
else()
  pn_missing_dependency_test(fuzz_regressions_oiio "OpenImageIO (libopenimageio-dev)" LABELS "unit;fuzz-replay")
  pn_missing_dependency_test(compare_read_agreement "OpenImageIO (libopenimageio-dev)" LABELS "unit;compare")
endif()

if(PENUMBRA_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PENUMBRA_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  foreach(t ${PN_FUZZ_TARGETS})
    pn_fuzz_target(fuzz_${t} ${t})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
endif()

# Fuzzing runs, through tools/dev/fuzz.sh in a clang build of its own under this build directory
# (built on the first run; exit 77 = skipped when clang/libFuzzer is missing, a failure with CI=true).
#   fuzz_short: 20 s per target in the default suite, all four (80 s of fuzzing plus the first
#               build of the fuzz tree). oiio joined once the comparison tool pre-checked EXR
#               headers with OpenEXRCore (tests/fuzz/regressions/oiio/ were 13-50 s stalls).
#   fuzz_long:  10 million executions per target, all four (label fuzz-long, not in `make check`).
if(NOT PENUMBRA_FUZZ)
  set(PN_FUZZ_SH ${PROJECT_SOURCE_DIR}/tools/dev/fuzz.sh --build-dir ${PROJECT_BINARY_DIR}/fuzz-build)
  set(PN_FUZZ_WRAP sh ${PN_SKIP_SH} --wrap)
  set(PN_FUZZ_NEEDS "clang with libFuzzer (clang libclang-rt-14-dev)" --)
  add_test(NAME fuzz_short COMMAND ${PN_FUZZ_WRAP} fuzz_short ${PN_FUZZ_NEEDS}
           bash ${PN_FUZZ_SH} --seed 1 --targets "scene probes exr oiio" 20)
  set_tests_properties(fuzz_short PROPERTIES LABELS "fuzz" TIMEOUT 900 SKIP_RETURN_CODE 77)
  add_test(NAME fuzz_long COMMAND ${PN_FUZZ_WRAP} fuzz_long ${PN_FUZZ_NEEDS} bash ${PN_FUZZ_SH} --runs 10000000 7200)
  set_tests_properties(fuzz_long PROPERTIES LABELS "fuzz-long" TIMEOUT 36000 SKIP_RETURN_CODE 77)
endif()
