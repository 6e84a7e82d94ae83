# The `wts` command-line program: one subcommand per stage; see docs/cli.md.
file(GLOB WTS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(wts ${WTS_CLI_SOURCES})
target_link_libraries(wts PRIVATE wts::methods wts::sim wts::planning wts::robot CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb wts_warnings)
