# wts::geometry: frames, meshes, procedural objects, scenes, cameras, ray casting, noise, clouds, occupancy.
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

add_library(wts_geometry ${WTS_GEOMETRY_SOURCES} $<TARGET_OBJECTS:wts_geometry_cgal>)
add_library(wts::geometry ALIAS wts_geometry)
target_include_directories(wts_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_geometry
  PUBLIC Eigen3::Eigen wts::octomap
  PRIVATE wts::embree fcl TBB::tbb PNG::PNG nlohmann_json::nlohmann_json Threads::Threads wts_warnings
          CGAL::CGAL)
