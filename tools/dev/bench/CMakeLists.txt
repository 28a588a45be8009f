# The Embree 3 packet baseline of `make bench` (tools/dev/bench.sh): built only when Embree is found.
if(embree_FOUND)
  add_executable(penumbra-embree-baseline embree_baseline.c)
  target_link_libraries(penumbra-embree-baseline PRIVATE penumbra_core embree Threads::Threads m)
  set_target_properties(penumbra-embree-baseline PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
