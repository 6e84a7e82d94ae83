find_package(benchmark REQUIRED)
# Each bench_*.cpp is one Google Benchmark program; peers (bare Embree, ...) run in the same program.
file(GLOB WTS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${WTS_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE wts::geometry wts::embree TBB::tbb benchmark::benchmark wts_warnings)
endforeach()
