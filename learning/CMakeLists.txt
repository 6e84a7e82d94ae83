# wts::learning: the affordance network on Eigen (parameter store, layers with explicit backward passes,
# Adam, the four models behind model.h, checkpoints). Needs only wts::core, Eigen and nlohmann_json.
# The dense float products (learning/kernels/sgemm.h), built for the machine's instruction set
# (cmake/WtsArch.cmake) in a shared library whose Eigen code stays hidden inside it.
add_library(wts_learning_kernels SHARED ${CMAKE_CURRENT_SOURCE_DIR}/kernels/sgemm.cpp)
target_include_directories(wts_learning_kernels PRIVATE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_learning_kernels PRIVATE Eigen3::Eigen wts_warnings wts_arch)
set_target_properties(wts_learning_kernels PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Single-threaded Eigen (the callers split work), packing buffers on the stack (no allocation per call).
target_compile_definitions(wts_learning_kernels PRIVATE EIGEN_DONT_PARALLELIZE EIGEN_STACK_ALLOCATION_LIMIT=524288
                           "WTS_SGEMM_TARGET=\"${WTS_ARCH_FLAG}\"")

file(GLOB WTS_LEARNING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(wts_learning STATIC ${WTS_LEARNING_SOURCES})
add_library(wts::learning ALIAS wts_learning)
target_include_directories(wts_learning PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(wts_learning PUBLIC wts::core Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE wts_warnings wts_learning_kernels)
# Let GCC vectorise the attention edge loops with its normal cost model (the -O2 default "very-cheap" model
# skips loops that need an epilogue; a GCC flag, not given to clang), and no errno from math functions (std::exp/std::erf in the softmax and
# GELU loops), and `#pragma omp simd` reductions in the edge loops (no OpenMP runtime: -fopenmp-simd only honours the simd pragmas).
target_compile_options(wts_learning PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic> $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed> -fno-math-errno -fopenmp-simd -fno-trapping-math)
# Eigen's GEMM takes its packing buffers from the stack up to this size (default 128 KiB) and from the heap
# above it (the kernel library has the same limit for the float products; this one is for the double ones and
# the small Eigen products left here); Score's products (<= ~150 x 256 x 256 floats) fit in 512 KiB, so scoring allocates nothing after
# warm-up (tests/learning/malloc_test.cpp). Bigger training products still use the heap.
target_compile_definitions(wts_learning PRIVATE EIGEN_STACK_ALLOCATION_LIMIT=524288)
