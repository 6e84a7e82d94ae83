# wts::robot: the robot from URDF (urdfdom), kinematics and IK, collision (FCL) against the true and the
# perceived world, clearance, viewing configurations; the shipped robot descriptions (models/*.urdf).

# The shipped robots' URDFs and description files, compiled in (RobotModel::Shipped).
set(WTS_ROBOT_NAMES sawyer panda)
set(WTS_ROBOT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/models)
set(WTS_ROBOT_FILES)
foreach(name ${WTS_ROBOT_NAMES})
  list(APPEND WTS_ROBOT_FILES ${WTS_ROBOT_DIR}/${name}.urdf ${WTS_ROBOT_DIR}/${name}.yaml)
endforeach()
set(WTS_SHIPPED_ROBOTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/shipped_robots.cpp)
add_custom_command(
  OUTPUT ${WTS_SHIPPED_ROBOTS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${WTS_SHIPPED_ROBOTS_CPP} "-DNAMES=${WTS_ROBOT_NAMES}" -DDIR=${WTS_ROBOT_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${WTS_ROBOT_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding the shipped robot URDFs and descriptions"
  VERBATIM)

file(GLOB WTS_ROBOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_robot ${WTS_ROBOT_SOURCES} ${WTS_SHIPPED_ROBOTS_CPP})
add_library(wts::robot ALIAS wts_robot)
target_include_directories(wts_robot PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_robot PUBLIC wts::perception fcl PRIVATE urdfdom::urdfdom_model assimp::assimp wts_warnings)
