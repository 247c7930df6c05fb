# Google Benchmark binaries (TOF_BUILD_BENCHMARKS). Figures: docs/performance.md;
# scripts/bench.sh builds and runs them.
add_executable(tof-bench-estimators estimators_benchmark.cc)
target_link_libraries(tof-bench-estimators PRIVATE tof_core benchmark::benchmark)

add_executable(tof-bench-pipeline pipeline_benchmark.cc)
target_link_libraries(tof-bench-pipeline PRIVATE tof_core tof_sim benchmark::benchmark)
