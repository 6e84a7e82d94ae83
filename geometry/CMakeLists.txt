# wts::geometry: frames, meshes, procedural objects and structures, scenes (generation and files), camera
# models, FCL convex parts.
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

add_library(wts_geometry ${WTS_GEOMETRY_SOURCES})
add_library(wts::geometry ALIAS wts_geometry)
target_include_directories(wts_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_geometry
  PUBLIC wts::core Eigen3::Eigen fcl nlohmann_json::nlohmann_json
  PRIVATE wts_warnings
          # An object library linked directly adds its objects, and its PRIVATE CGAL link libraries come
          # along as link-only: no other TU gets CGAL's flags (-frounding-math) or include paths.
          wts_geometry_cgal)
