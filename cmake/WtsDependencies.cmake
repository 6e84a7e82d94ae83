# Finds the third-party libraries the wts targets link, with the Debian 12 gotchas handled
# (see docs/dependencies.md): un-namespaced embree/octomap/fcl/yaml-cpp targets are wrapped in wts:: aliases.
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(CGAL REQUIRED)
find_package(embree 3 REQUIRED)
find_package(octomap REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(TBB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# Open MPI (libopenmpi-dev) for `mpirun -n N wts collect|eval|train` (core/mpi.h). Optional: without it, or
# with -DWTS_MPI=OFF, wts is the same program for one process.
set(WTS_HAVE_MPI OFF)
if(WTS_MPI)
  find_package(MPI COMPONENTS C)  # the C API only (core/mpi.cpp): no C++ bindings library
  if(MPI_C_FOUND)
    set(WTS_HAVE_MPI ON)
    message(STATUS "wts: MPI ${MPI_C_VERSION} (mpirun -n N wts collect|eval|train)")
  else()
    message(STATUS "wts: MPI not found: one process only (apt install libopenmpi-dev openmpi-bin)")
  endif()
endif()

if(NOT TARGET wts::embree)
  add_library(wts_embree INTERFACE)
  target_link_libraries(wts_embree INTERFACE embree)
  add_library(wts::embree ALIAS wts_embree)
  add_library(wts_octomap INTERFACE)
  target_include_directories(wts_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(wts_octomap INTERFACE octomap octomath)
  add_library(wts::octomap ALIAS wts_octomap)
endif()

# ---- robot, collision, planning ----------------------------------------------------------------------
find_package(assimp REQUIRED)                      # -> assimp::assimp: COLLADA collision meshes (robot/)
find_package(urdfdom REQUIRED)                     # no version file on Debian 12: never ask for a version
find_package(ompl REQUIRED)                        # no imported target; OMPL_LIBRARIES names a missing boost lib
find_library(WTS_OMPL_LIBRARY NAMES ompl HINTS ${OMPL_LIBRARY_DIR} REQUIRED)
if(NOT TARGET wts::ompl)
  add_library(wts_ompl INTERFACE)
  target_include_directories(wts_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIR} ${OMPL_INCLUDE_DIRS})
  target_link_libraries(wts_ompl INTERFACE ${WTS_OMPL_LIBRARY} Eigen3::Eigen)
  add_library(wts::ompl ALIAS wts_ompl)
endif()

# Orocos KDL is a test and benchmark peer only: our FK and Jacobians must equal KDL's.
if(WTS_BUILD_TESTS OR WTS_BUILD_BENCH)
  find_package(orocos_kdl REQUIRED)
  find_library(WTS_KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
  if(NOT TARGET wts::kdl_peer)
    add_library(wts_kdl_peer INTERFACE)
    target_include_directories(wts_kdl_peer SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(wts_kdl_peer INTERFACE ${orocos_kdl_LIBRARIES} ${WTS_KDL_PARSER_LIBRARY})
    add_library(wts::kdl_peer ALIAS wts_kdl_peer)
  endif()
endif()

# ---- start-configuration optimisation (optimize/) ------------------------------------------------------
find_package(Ceres 2.1 REQUIRED)                   # -> Ceres::ceres (static libceres.a, pulls glog/gflags)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)  # -> PkgConfig::IPOPT (no CMake config; 3.11 needs -DHAVE_CSTDDEF, in its cflags)
