# tools/dev/CMakeLists.txt - the developer tools that build something: the Embree baseline of
# `make bench` (bench) and the Sobol table generator (gen_sobol). The scripts here build nothing.
add_subdirectory(bench)
add_subdirectory(gen_sobol)
