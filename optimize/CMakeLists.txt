# wts::optimize: the start-configuration problem (paper eq. 1) and its Ipopt and Ceres solvers, multi-start.
# The learned-affordance adapter (affordance_objective.cpp) needs wts::learning and is compiled only when
# that target exists (learning/ is added before optimize/ in the top-level CMakeLists.txt) and
# WTS_OPTIMIZE_WITH_LEARNING is on (the default).
set(WTS_OPTIMIZE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/start_problem.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/start_solver.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ipopt_solver.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ceres_solver.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/multi_start.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_objectives.cpp)
add_library(wts_optimize ${WTS_OPTIMIZE_SOURCES})
add_library(wts::optimize ALIAS wts_optimize)
target_include_directories(wts_optimize PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_optimize PUBLIC wts::geometry Ceres::ceres PRIVATE PkgConfig::IPOPT wts_warnings)
option(WTS_OPTIMIZE_WITH_LEARNING "Build optimize/'s learned-affordance adapter (needs wts::learning)" ON)
if(TARGET wts::learning AND WTS_OPTIMIZE_WITH_LEARNING)
  target_sources(wts_optimize PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/affordance_objective.cpp)
  target_link_libraries(wts_optimize PUBLIC wts::learning)
  target_compile_definitions(wts_optimize PUBLIC WTS_HAVE_LEARNING=1)
endif()
