# wts::optimize: the start-configuration problem (paper eq. 1), its Ipopt and Ceres solvers, the multi-start,
# and the learned affordance as its objective (affordance_objective.*, on wts::learning).
file(GLOB WTS_OPTIMIZE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_optimize ${WTS_OPTIMIZE_SOURCES})
add_library(wts::optimize ALIAS wts_optimize)
target_include_directories(wts_optimize PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_optimize PUBLIC wts::robot wts::learning Ceres::ceres PRIVATE PkgConfig::IPOPT wts_warnings)
