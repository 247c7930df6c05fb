# tof_core: the numerical library. Eigen only; no network code.
add_library(tof_core STATIC
  src/status.cc
  src/frequency_plan.cc
  src/mosaic_tile.cc
  src/decode.cc
  src/pixel_paths.cc
  src/estimator.cc
  src/estimator_support.cc
  src/baseline_estimator.cc
  src/idft_estimator.cc
  src/matrix_pencil.cc
  src/path_count.cc
  src/irf_calibration.cc
  src/self_compensation.cc
  src/cadzow.cc
  src/calibration.cc
  src/depth_maps.cc
  src/worker_pool.cc
  src/make_estimator.cc
  src/refinement_chain.cc
  src/pipeline.cc
)
target_include_directories(tof_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_core PUBLIC Eigen3::Eigen Threads::Threads)

add_executable(tof-demo tools/demo_main.cc)
target_link_libraries(tof-demo PRIVATE tof_core CLI11::CLI11)

# Accuracy work: Cramer-Rao bound and nonlinear least-squares polishing.
target_sources(tof_core PRIVATE
  src/crlb.cc
  src/path_polish.cc
)

# Performance work: fast estimator kernels.
# The batch kernel is compiled once per instruction set and dispatched at run
# time (kernel_isa.cc), so the default portable build still uses
# AVX2/AVX-512 where the CPU has them. -fno-math-errno lets sqrt vectorise;
# -ffp-contract=fast allows FMA in the kernel only.
target_sources(tof_core PRIVATE
  src/kernel_isa.cc
  src/fast_matrix_pencil.cc
  src/fast_matrix_pencil_kernel_generic.cc
  src/fast_matrix_pencil_kernel_avx2.cc
  src/fast_matrix_pencil_kernel_avx512.cc
)
set(TOF_FAST_KERNEL_FLAGS -fno-math-errno -ffp-contract=fast -Wno-psabi)
set_source_files_properties(src/fast_matrix_pencil_kernel_generic.cc
  PROPERTIES COMPILE_OPTIONS "${TOF_FAST_KERNEL_FLAGS}")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64"
   AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/fast_matrix_pencil_kernel_avx2.cc
    PROPERTIES COMPILE_OPTIONS "${TOF_FAST_KERNEL_FLAGS};-mavx2;-mfma")
  set_source_files_properties(src/fast_matrix_pencil_kernel_avx512.cc
    PROPERTIES COMPILE_OPTIONS
    "${TOF_FAST_KERNEL_FLAGS};-mavx512f;-mavx512dq;-mavx512vl;-mavx2;-mfma")
  set_source_files_properties(src/kernel_isa.cc
    PROPERTIES COMPILE_DEFINITIONS TOF_KERNEL_X86_VARIANTS)
endif()

# Performance work: batched polishing (same per-ISA compilation and run-time
# dispatch as the fast matrix pencil kernel).
target_sources(tof_core PRIVATE
  src/fast_polish.cc
  src/fast_polish_kernel_generic.cc
  src/fast_polish_kernel_avx2.cc
  src/fast_polish_kernel_avx512.cc
)
set_source_files_properties(src/fast_polish_kernel_generic.cc
  PROPERTIES COMPILE_OPTIONS "${TOF_FAST_KERNEL_FLAGS}")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64"
   AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/fast_polish_kernel_avx2.cc
    PROPERTIES COMPILE_OPTIONS "${TOF_FAST_KERNEL_FLAGS};-mavx2;-mfma")
  set_source_files_properties(src/fast_polish_kernel_avx512.cc
    PROPERTIES COMPILE_OPTIONS
    "${TOF_FAST_KERNEL_FLAGS};-mavx512f;-mavx512dq;-mavx512vl;-mavx2;-mfma")
endif()
