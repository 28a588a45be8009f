# Running an established renderer as a child process (POV-Ray, Blender): work directory, log,
# timing, failure line. Shared by penumbra-pov and penumbra-cycles.
add_library(pn_peer STATIC peer_run.c)
target_include_directories(pn_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pn_peer PUBLIC penumbra_core)
