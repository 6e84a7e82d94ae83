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

wts_add_tests(geometry wts::geometry)
wts_add_tests(core wts::core)
wts_add_tests(perception wts::perception)
wts_add_tests(robot wts::robot wts::kdl_peer)

# Proof that FK and Jacobians allocate nothing: kinematics.cpp and robot_model.cpp are compiled again into
# this program with Eigen's runtime malloc guard and assertions on (-UNDEBUG; eigen_assert throws, see
# robot/eigen_malloc_guard.h), and the test replaces operator new to count std allocations. Everything else
# comes from the static wts::robot: its copies of those two objects are never pulled from the archive because
# every symbol they define is already defined here.
add_executable(wts_malloc_tests robot/kinematics_malloc_test.cpp
               ${PROJECT_SOURCE_DIR}/robot/kinematics.cpp ${PROJECT_SOURCE_DIR}/robot/robot_model.cpp)
target_link_libraries(wts_malloc_tests PRIVATE wts::robot urdfdom::urdfdom_model fcl GTest::gtest
                      GTest::gtest_main wts_warnings)
target_compile_definitions(wts_malloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC WTS_MALLOC_TESTS)
target_compile_options(wts_malloc_tests PRIVATE -UNDEBUG
                       -include ${CMAKE_CURRENT_SOURCE_DIR}/robot/eigen_malloc_guard.h)
gtest_discover_tests(wts_malloc_tests DISCOVERY_TIMEOUT 60)
wts_add_tests(planning wts::planning wts::ompl)
wts_add_tests(learning wts::learning)
wts_add_tests(optimize wts::optimize)
wts_add_tests(sim wts::sim fcl)
wts_add_tests(methods wts::methods)
wts_add_tests(experiments wts_cli)
if(TARGET wts_experiments_tests)
  target_compile_definitions(wts_experiments_tests PRIVATE WTS_EXE="$<TARGET_FILE:wts>")
  add_dependencies(wts_experiments_tests wts)
  if(WTS_HAVE_MPI)  # tests/experiments/mpi_cli_test.cpp runs the program under mpirun
    target_compile_definitions(wts_experiments_tests PRIVATE WTS_MPIRUN="${MPIEXEC_EXECUTABLE}")
  endif()
endif()
# The paper's table scripts (experiments/scripts/table1-3.sh, figures.sh) end to end at SCALE=tiny.
add_test(NAME Experiments.TableScriptsRunAtTinyScale
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/experiments/tables_test.sh $<TARGET_FILE:wts>
                 ${CMAKE_CURRENT_BINARY_DIR}/tables_work)
set_tests_properties(Experiments.TableScriptsRunAtTinyScale PROPERTIES TIMEOUT 600)
# The behaviour-cloned skills' script (experiments/scripts/bc_skills.sh) end to end on tiny settings.
add_test(NAME Experiments.BcSkillsScriptRunsAtTinyScale
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/experiments/bc_skills_test.sh $<TARGET_FILE:wts>
                 ${CMAKE_CURRENT_BINARY_DIR}/bc_skills_work)
set_tests_properties(Experiments.BcSkillsScriptRunsAtTinyScale PROPERTIES TIMEOUT 300)
# The ceiling script (experiments/scripts/ceiling.sh) at SCALE=tiny on env type 1, both skills (seconds).
add_test(NAME Experiments.CeilingScriptRunsAtTinyScale
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/experiments/ceiling_script_test.sh $<TARGET_FILE:wts>
                 ${CMAKE_CURRENT_BINARY_DIR}/ceiling_work)
set_tests_properties(Experiments.CeilingScriptRunsAtTinyScale PROPERTIES TIMEOUT 300)
# The object set script (experiments/scripts/object_set.sh) at SCALE=tiny: seen and unseen objects.
add_test(NAME Experiments.ObjectSetScriptRunsAtTinyScale
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/experiments/object_set_test.sh $<TARGET_FILE:wts>
                 ${CMAKE_CURRENT_BINARY_DIR}/object_set_work)
set_tests_properties(Experiments.ObjectSetScriptRunsAtTinyScale PROPERTIES TIMEOUT 300)
# The Slurm batch script outside Slurm, on 2 MPI processes, running a table script at a tiny scale.
if(WTS_HAVE_MPI)
  add_test(NAME Cluster.SbatchScriptRunsATableOnMpiProcesses
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cluster/sbatch_test.sh $<TARGET_FILE:wts>
                   ${CMAKE_CURRENT_BINARY_DIR}/sbatch_work)
endif()

# The viewer page in a real browser: tests/viewer/browser_test.mjs runs `wts scene` and `wts view`, then opens
# the page in Debian's headless Chromium through playwright-core (both from scripts/setup.sh; the script finds
# viewer/node_modules from its own location). Without Node.js the test still exists and fails, so that a
# machine without the viewer's tools cannot pass by skipping it.
find_program(NODE node)
if(NODE)
  add_test(NAME Viewer.BrowserRendersASceneView
           COMMAND ${NODE} ${PROJECT_SOURCE_DIR}/tests/viewer/browser_test.mjs $<TARGET_FILE:wts>
                   ${CMAKE_CURRENT_BINARY_DIR}/viewer_work)
else()
  add_test(NAME Viewer.BrowserRendersASceneView
           COMMAND ${CMAKE_COMMAND} -E echo "viewer: node not found at configure time: install Node.js 20 and npm,"
                   "run scripts/setup.sh and configure again")
  set_tests_properties(Viewer.BrowserRendersASceneView PROPERTIES FAIL_REGULAR_EXPRESSION "node not found")
endif()
set_tests_properties(Viewer.BrowserRendersASceneView PROPERTIES TIMEOUT 120)
