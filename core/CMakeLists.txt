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
  src/pipeline.cc
)
target_include_directories(tof_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_core PUBLIC Eigen3::Eigen Threads::Threads)

add_executable(tof-demo tools/demo_main.cc)
target_link_libraries(tof-demo PRIVATE tof_core CLI11::CLI11)

# Accuracy work: Cramer-Rao bound and nonlinear least-squares polishing.
# (sources added here)

# Performance work: fast estimator kernels.
# (sources added here)
