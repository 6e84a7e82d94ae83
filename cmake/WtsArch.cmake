# Instruction set of the build (docs/benchmarks.md, "Instruction set").
#
#   WTS_ARCH=auto       (default) the highest of -march=x86-64-v4 (AVX-512, Skylake-X / Zen 4 and later) and
#                       -march=x86-64-v3 (AVX2 + FMA, Haswell / Zen 1 and later) that the compiler accepts and
#                       whose test program runs on the build machine; else none
#   WTS_ARCH=none       the compiler's default target (x86-64: SSE2 only), for binaries copied to other machines
#   WTS_ARCH=<value>    -march=<value>, e.g. native or x86-64-v4
#
# Only the network's dense float products (learning/kernels/sgemm.cpp) are built for it, in their own shared
# library with hidden symbols, through the `wts_arch` interface target: the products run 2-3x faster with
# AVX2 + FMA or AVX-512 (bench/learning_vs_torch.sh). Building more of the project for it does not work:
# - the whole project on x86-64-v3: ceres::GradientChecker crashed (the heap-block mismatch below, against
#   Debian's prebuilt Ceres, which frees with free());
# - all of learning/ on x86-64-v4 (EIGEN_MAX_ALIGN_BYTES 16 to keep Eigen's object layout): Eigen then
#   allocates 64-byte aligned heap blocks with its own offset scheme (EIGEN_DEFAULT_ALIGN_BYTES 64) while the
#   other units use malloc/free, which breaks the heap when a block crosses; with
#   EIGEN_MALLOC_ALREADY_ALIGNED=1 (plain malloc) its vectorised loops peel by the run-time address, and
#   training gave different bits for 1 and 3 threads (Train.ParametersDoNotDependOnThreadCount).
# The kernel library shares no Eigen object with the rest (plain pointers only) and its results do not
# depend on alignment (tests/learning/dense_test.cpp).
set(WTS_ARCH "auto" CACHE STRING "Instruction set: auto, none, or a -march value (e.g. native, x86-64-v3)")

set(WTS_ARCH_FLAG "")
if(WTS_ARCH STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    include(CheckCXXSourceRuns)
    # x86-64-v4: AVX-512 F/BW/DQ/VL; x86-64-v3: AVX2 + FMA. Each probe uses its level's instructions and
    # checks the arithmetic, so a machine that lacks them (SIGILL) or a compiler that rejects the flag fails it.
    set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v4")
    check_cxx_source_runs([=[
      #include <immintrin.h>
      int main() {
        volatile float in[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
        __m512 a = _mm512_loadu_ps(const_cast<float*>(in));
        __m512 b = _mm512_fmadd_ps(a, a, a);
        __m512i c = _mm512_add_epi16(_mm512_castps_si512(b), _mm512_setzero_si512());
        __m256 d = _mm256_max_ps(_mm512_castps512_ps256(_mm512_castsi512_ps(c)), _mm256_setzero_ps());
        float out[16];
        _mm512_storeu_ps(out, _mm512_castsi512_ps(c));
        float low[8];
        _mm256_storeu_ps(low, d);
        return out[15] == 272.0f && low[7] == 72.0f ? 0 : 1;
      }]=] WTS_HAVE_X86_64_V4)
    set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
    check_cxx_source_runs([=[
      #include <immintrin.h>
      int main() {
        volatile float in[8] = {1, 2, 3, 4, 5, 6, 7, 8};
        __m256 a = _mm256_loadu_ps(const_cast<float*>(in));
        __m256 b = _mm256_fmadd_ps(a, a, a);
        __m256i c = _mm256_add_epi32(_mm256_castps_si256(b), _mm256_set1_epi32(0));
        float out[8];
        _mm256_storeu_ps(out, _mm256_castsi256_ps(c));
        return out[7] == 72.0f ? 0 : 1;
      }]=] WTS_HAVE_X86_64_V3)
    unset(CMAKE_REQUIRED_FLAGS)
    if(WTS_HAVE_X86_64_V4)
      set(WTS_ARCH_FLAG "-march=x86-64-v4")
    elseif(WTS_HAVE_X86_64_V3)
      set(WTS_ARCH_FLAG "-march=x86-64-v3")
    endif()
  endif()
elseif(NOT WTS_ARCH STREQUAL "none")
  set(WTS_ARCH_FLAG "-march=${WTS_ARCH}")
endif()

add_library(wts_arch INTERFACE)
if(WTS_ARCH_FLAG)
  target_compile_options(wts_arch INTERFACE ${WTS_ARCH_FLAG})
  # GCC 12 warns about its own AVX-512 intrinsics once Eigen inlines them: _mm512_undefined_*() initialises a
  # variable with itself (GCC bug 105593, fixed in 13). Only these two warnings, only for that compiler.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(wts_arch INTERFACE -Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
  message(STATUS "wts: the network's float products built for ${WTS_ARCH_FLAG} (WTS_ARCH=${WTS_ARCH})")
else()
  message(STATUS "wts: the network's float products built for the compiler's default target (WTS_ARCH=${WTS_ARCH})")
endif()
