# Client tests: unit tests of the client library, and end-to-end tests that
# run the real tof-server, tof-client and tof-loadgen binaries.
tof_add_test(client_unit_test
  SOURCES
    path_rmse_test.cc
    latency_stats_test.cc
    recording_test.cc
    target_policy_test.cc
    options_test.cc
    calibration_sweep_test.cc
    stream_runner_test.cc
    async_stream_runner_test.cc
    balancing_test.cc
    client_pipeline_test.cc
    depth_output_test.cc
  LIBS tof_client)

# End-to-end: scripts/e2e_client.sh <scenario> <tof-server> <tof-client>
# <tof-loadgen>; each scenario starts its own server on a free loopback port
# with a temporary calibration directory and stops it on any exit.
if(TARGET tof-server)
  foreach(scenario stream replay loadgen health calib tls)
    add_test(NAME client_e2e_${scenario}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e_client.sh ${scenario}
        $<TARGET_FILE:tof-server> $<TARGET_FILE:tof-client>
        $<TARGET_FILE:tof-loadgen>)
    set_tests_properties(client_e2e_${scenario} PROPERTIES
      LABELS "e2e" TIMEOUT 180)
  endforeach()
endif()

# scripts/chaos.sh: three replicas, 8 streams round robin, a replica killed,
# one drained, one stopped; every frame answered once, in order.
if(TARGET tof-server)
  add_test(NAME chaos_failover
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/chaos.sh --build-dir ${PROJECT_BINARY_DIR})
  set_tests_properties(chaos_failover PROPERTIES LABELS "chaos" TIMEOUT 300 RUN_SERIAL TRUE)
endif()
