# wts::geometry: frames, meshes, procedural objects, scenes, cameras, ray casting, noise, clouds, occupancy,
# and the robot (URDF, kinematics, collision, clearance, viewing configurations).
#
# CGAL is confined to the translation units named cgal_*.cpp (CGAL headers cost ~40 s per TU to compile):
# they form their own object library so that no other TU sees CGAL's include paths or -frounding-math.
file(GLOB WTS_GEOMETRY_CGAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cgal_*.cpp)
file(GLOB WTS_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM WTS_GEOMETRY_SOURCES ${WTS_GEOMETRY_CGAL_SOURCES})

add_library(wts_geometry_cgal OBJECT ${WTS_GEOMETRY_CGAL_SOURCES})
target_include_directories(wts_geometry_cgal PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(wts_geometry_cgal PRIVATE CGAL::CGAL Eigen3::Eigen wts_warnings)
set_target_properties(wts_geometry_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The shipped robot descriptions, compiled in (RobotModel::Shipped).
set(WTS_ROBOT_NAMES sawyer panda)
set(WTS_ROBOT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/robot/models)
set(WTS_ROBOT_FILES)
foreach(name ${WTS_ROBOT_NAMES})
  list(APPEND WTS_ROBOT_FILES ${WTS_ROBOT_DIR}/${name}.urdf)
endforeach()
set(WTS_SHIPPED_ROBOTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/shipped_robots.cpp)
add_custom_command(
  OUTPUT ${WTS_SHIPPED_ROBOTS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${WTS_SHIPPED_ROBOTS_CPP} "-DNAMES=${WTS_ROBOT_NAMES}" -DDIR=${WTS_ROBOT_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${WTS_ROBOT_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding the shipped robot URDFs"
  VERBATIM)

add_library(wts_geometry ${WTS_GEOMETRY_SOURCES} ${WTS_SHIPPED_ROBOTS_CPP})
add_library(wts::geometry ALIAS wts_geometry)
target_include_directories(wts_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_geometry
  PUBLIC Eigen3::Eigen wts::octomap fcl
  PRIVATE wts::embree TBB::tbb PNG::PNG nlohmann_json::nlohmann_json Threads::Threads wts_warnings
          urdfdom::urdfdom_model
          # An object library linked directly adds its objects, and its PRIVATE CGAL link libraries come
          # along as link-only: no other TU gets CGAL's flags (-frounding-math) or include paths.
          wts_geometry_cgal)
