# wts::sim: the skills' world: scripted skills, collision-monitored execution, Bullet physics judges, the
# grasp and place oracles, episodes and training rollouts, the rollout dataset format (HDF5).
find_package(Bullet REQUIRED)   # CMake's FindBullet module (the package config is broken on Debian 12); float build
file(GLOB WTS_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_sim ${WTS_SIM_SOURCES})
add_library(wts::sim ALIAS wts_sim)
target_include_directories(wts_sim PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_include_directories(wts_sim SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(wts_sim PUBLIC wts::planning wts::robot PRIVATE ${BULLET_LIBRARIES} fcl wts_warnings)
include(${CMAKE_CURRENT_SOURCE_DIR}/Hdf5.cmake)  # rollout datasets (sim/dataset.h): links HDF5 C into wts_sim
