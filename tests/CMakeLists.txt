find_package(GTest REQUIRED)
include(GoogleTest)
# One test program per source folder, mirroring the tree: tests/<folder>/*.cpp -> wts_<folder>_tests.
function(wts_add_tests folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target wts_${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main wts_warnings)
  target_compile_definitions(${target} PRIVATE WTS_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
endfunction()

wts_add_tests(geometry wts::geometry wts::embree fcl TBB::tbb PNG::PNG nlohmann_json::nlohmann_json
              wts::kdl_peer urdfdom::urdfdom_model)

# Proof that FK and Jacobians allocate nothing (STYLE.md item 2): kinematics.cpp and robot_model.cpp are
# compiled again into this program with Eigen's runtime malloc guard and assertions on (-UNDEBUG; eigen_assert
# throws, see geometry/eigen_malloc_guard.h), and the test replaces operator new to count std allocations.
# Everything else comes from the static wts::geometry: its copies of those two objects are never pulled
# from the archive because every symbol they define is already defined here.
add_executable(wts_malloc_tests geometry/kinematics_malloc_test.cpp
               ${PROJECT_SOURCE_DIR}/geometry/kinematics.cpp ${PROJECT_SOURCE_DIR}/geometry/robot_model.cpp)
target_link_libraries(wts_malloc_tests PRIVATE wts::geometry urdfdom::urdfdom_model fcl GTest::gtest
                      GTest::gtest_main wts_warnings)
target_compile_definitions(wts_malloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC WTS_MALLOC_TESTS)
target_compile_options(wts_malloc_tests PRIVATE -UNDEBUG
                       -include ${CMAKE_CURRENT_SOURCE_DIR}/geometry/eigen_malloc_guard.h)
gtest_discover_tests(wts_malloc_tests DISCOVERY_TIMEOUT 60)
wts_add_tests(planning wts::planning wts::geometry wts::ompl)
if(TARGET wts::learning)
  wts_add_tests(learning wts::learning nlohmann_json::nlohmann_json)
endif()
if(TARGET wts::optimize)
  wts_add_tests(optimize wts::optimize wts::geometry)
endif()
if(TARGET wts::sim)
  wts_add_tests(sim wts::sim wts::geometry fcl)
endif()
wts_add_tests(experiments wts::learning wts::sim wts::geometry nlohmann_json::nlohmann_json)
if(TARGET wts_experiments_tests)
  target_compile_definitions(wts_experiments_tests PRIVATE WTS_EXE="$<TARGET_FILE:wts>")
  add_dependencies(wts_experiments_tests wts)
endif()
