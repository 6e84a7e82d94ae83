# wts::methods: the ways of choosing where a skill starts (Naive, Ours: the learned affordance maximised by
# optimize/'s solvers) and the affordance model's inputs built from rollout datasets and observations.
file(GLOB WTS_METHODS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_methods ${WTS_METHODS_SOURCES})
add_library(wts::methods ALIAS wts_methods)
target_include_directories(wts_methods PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_methods PUBLIC wts::sim wts::optimize wts::learning PRIVATE wts_warnings)
