# Shadow-segment back-ends (src/geometry/world.c, bvh.c, visibility_embree.c): brute force, BVH and Embree
# against the exact double loop, and whole renders Embree vs BVH.
pn_unit_test(test_visibility SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_visibility.c TIMEOUT 120 SKIPPABLE)
