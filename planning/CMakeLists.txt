# wts::planning: OMPL RRT-Connect in joint space against the perceived world, shortcutting, timing.
file(GLOB WTS_PLANNING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_planning ${WTS_PLANNING_SOURCES})
add_library(wts::planning ALIAS wts_planning)
target_include_directories(wts_planning PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_planning PUBLIC wts::robot PRIVATE wts::ompl wts_warnings)
