# tof_io: .npy read/write and PNG images (depth maps, previews). Used by the
# simulator, the client and the tools.
add_library(tof_io STATIC
  src/io/npy.cc
  src/io/png.cc
)
target_include_directories(tof_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_io PUBLIC tof_core PRIVATE PNG::PNG)

# tof_sim: the sensor simulator (scenes, correlation, noise, frames, sweeps).
add_library(tof_sim STATIC
  src/sim/sensor_config.cc
  src/sim/correlation_model.cc
  src/sim/csv.cc
  src/sim/noise_model.cc
  src/sim/scene.cc
  src/sim/builtin_scenes.cc
  src/sim/sensor_model.cc
  src/sim/calibration_sweep.cc
)
target_include_directories(tof_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tof_sim PUBLIC tof_core tof_io)

# tof-sim: command-line front end.
add_executable(tof-sim
  tools/cli_common.cc
  tools/cmd_render.cc
  tools/cmd_sweep.cc
  tools/tof_sim_main.cc
)
target_link_libraries(tof-sim PRIVATE tof_sim tof_io CLI11::CLI11)

if(TOF_BUILD_BENCHMARKS)
  add_executable(sim_benchmark bench/sim_benchmark.cc)
  target_link_libraries(sim_benchmark PRIVATE tof_sim benchmark::benchmark)
endif()
