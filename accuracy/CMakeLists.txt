# tof_accuracy: the accuracy harness (Monte Carlo experiments that regenerate
# the paper's tables from the simulator and the ideal model) and its CLI
# tof-accuracy. scripts/accuracy.sh runs every experiment and writes
# docs/accuracy.md.
add_library(tof_accuracy STATIC
  src/table.cc
  src/experiment.cc
  src/error_stats.cc
  src/ideal_model.cc
  src/efficiency.cc
  src/snr_sweep.cc
  src/method_chain.cc
  src/sim_bench.cc
  src/sim_common.cc
  src/frequencies.cc
  src/multipath.cc
  src/resolvability.cc
  src/timing.cc
  src/percentile.cc
)
target_include_directories(tof_accuracy PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tof_accuracy PUBLIC tof_core tof_sim)

add_executable(tof-accuracy tools/accuracy_main.cc)
target_link_libraries(tof-accuracy PRIVATE tof_accuracy CLI11::CLI11)
