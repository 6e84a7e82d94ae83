# wts::perception: what the cameras give: ray-cast depth (Embree), depth noise, segmented clouds, cuboids,
# occupancy (OctoMap), observations and their files (PLY, PNG, JSON, .bt).
file(GLOB WTS_PERCEPTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_perception ${WTS_PERCEPTION_SOURCES})
add_library(wts::perception ALIAS wts_perception)
target_include_directories(wts_perception PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_perception
  PUBLIC wts::geometry wts::octomap
  PRIVATE wts::embree TBB::tbb PNG::PNG wts_warnings)
# OctoMap's headers print progress ("Writing N nodes to output stream...") to stderr unless NDEBUG or this is
# defined; the debug-sanitize build keeps NDEBUG off, and stderr is for errors.
target_compile_definitions(wts_perception PRIVATE OCTOMAP_NODEBUGOUT)  # also robot/collision.cpp, sim/episode.cpp
