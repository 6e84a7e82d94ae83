find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per source folder, mirroring the tree.
file(GLOB WTS_GEOMETRY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp)
add_executable(wts_geometry_tests ${WTS_GEOMETRY_TESTS})
target_link_libraries(wts_geometry_tests PRIVATE wts::geometry wts::embree fcl TBB::tbb PNG::PNG
                      nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main wts_warnings)
target_compile_definitions(wts_geometry_tests PRIVATE WTS_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(wts_geometry_tests DISCOVERY_TIMEOUT 60)

file(GLOB WTS_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiments/*.cpp)
add_executable(wts_cli_tests ${WTS_CLI_TESTS})
target_link_libraries(wts_cli_tests PRIVATE wts::geometry nlohmann_json::nlohmann_json GTest::gtest
                      GTest::gtest_main wts_warnings)
target_compile_definitions(wts_cli_tests PRIVATE WTS_EXE="$<TARGET_FILE:wts>")
add_dependencies(wts_cli_tests wts)
gtest_discover_tests(wts_cli_tests DISCOVERY_TIMEOUT 60)
