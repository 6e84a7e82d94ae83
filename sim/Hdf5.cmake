# HDF5 (C API only, serial; Debian 12 libhdf5-dev 1.10.8) for the rollout datasets (sim/dataset.h).
# Include from sim/CMakeLists.txt after wts_sim is defined:
#   include(Hdf5.cmake)
# FindHDF5 try-compiles a C program, so the top-level project enables C (no C sources are compiled).
# It gives the imported target hdf5::hdf5 (CMake >= 3.19); older CMake: the variables.
find_package(HDF5 REQUIRED COMPONENTS C)
if(TARGET hdf5::hdf5)
  target_link_libraries(wts_sim PRIVATE hdf5::hdf5)
else()
  target_include_directories(wts_sim SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
  target_compile_definitions(wts_sim PRIVATE ${HDF5_C_DEFINITIONS})
  target_link_libraries(wts_sim PRIVATE ${HDF5_C_LIBRARIES})
endif()
