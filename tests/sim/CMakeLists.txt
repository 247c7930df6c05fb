# Sensor simulator and tof_io tests.
tof_add_test(tof_io_test
  SOURCES npy_test.cc png_test.cc
  LIBS tof_io)

tof_add_test(tof_sim_test
  SOURCES
    correlation_model_test.cc
    sensor_model_test.cc
    noise_test.cc
    scene_test.cc
    calibration_sweep_test.cc
  LIBS tof_sim)

tof_add_test(tof_sim_cli_test
  SOURCES cli_test.cc
  LIBS tof_io)
target_compile_definitions(tof_sim_cli_test PRIVATE
  TOF_SIM_BINARY="$<TARGET_FILE:tof-sim>")
add_dependencies(tof_sim_cli_test tof-sim)
