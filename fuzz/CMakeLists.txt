# libFuzzer targets, one per loader (docs/testing.md); built with WTS_FUZZ (the debug-sanitize preset, clang),
# run by scripts/fuzz.sh on the seed corpus wts_fuzz_seeds writes.
add_library(wts_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(wts_fuzz_support PUBLIC wts::core)

function(wts_fuzz_target name source)
  add_executable(fuzz_${name} ${source})
  target_link_libraries(fuzz_${name} PRIVATE wts_fuzz_support ${ARGN} wts_warnings)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()

wts_fuzz_target(scene scene_fuzz.cpp wts::geometry)
foreach(ext off obj ply stl)
  wts_fuzz_target(mesh_${ext} mesh_fuzz.cpp wts::geometry)
  target_compile_definitions(fuzz_mesh_${ext} PRIVATE WTS_FUZZ_MESH_EXT=".${ext}")
endforeach()
wts_fuzz_target(urdf urdf_fuzz.cpp wts::robot)
wts_fuzz_target(cuboids cuboids_fuzz.cpp wts::perception)
wts_fuzz_target(cloud cloud_fuzz.cpp wts::perception)
wts_fuzz_target(occupancy occupancy_fuzz.cpp wts::perception)
wts_fuzz_target(checkpoint checkpoint_fuzz.cpp wts::methods)
wts_fuzz_target(dataset dataset_fuzz.cpp wts_cli)
wts_fuzz_target(results results_fuzz.cpp wts_cli)

add_executable(wts_fuzz_seeds make_seeds.cpp)
target_link_libraries(wts_fuzz_seeds PRIVATE wts_cli wts_warnings)
