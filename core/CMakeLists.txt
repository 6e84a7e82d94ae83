# wts::core: the foundation every other library builds on: the error vocabulary, keyed random streams,
# timing, atomic files and whole-file reads, exclusive output locks, a deterministic parallel-for, one-line
# JSON objects, YAML read as JSON, the processes of an MPI run (core/mpi.h; Open MPI when found). Needs the C++
# library, nlohmann_json and yaml-cpp.
add_library(wts_core STATIC ${CMAKE_CURRENT_SOURCE_DIR}/file_io.cpp ${CMAKE_CURRENT_SOURCE_DIR}/json_writer.cpp
                      ${CMAKE_CURRENT_SOURCE_DIR}/output_lock.cpp ${CMAKE_CURRENT_SOURCE_DIR}/mpi.cpp
                      ${CMAKE_CURRENT_SOURCE_DIR}/yaml_json.cpp)
add_library(wts::core ALIAS wts_core)
target_include_directories(wts_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_core PUBLIC Threads::Threads nlohmann_json::nlohmann_json PRIVATE yaml-cpp wts_warnings)
if(WTS_HAVE_MPI)  # core/mpi.cpp is the only file that includes <mpi.h>
  target_compile_definitions(wts_core PRIVATE WTS_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  target_link_libraries(wts_core PRIVATE MPI::MPI_C)
endif()
