# tof_client: client library (channels, streaming, recordings, RMSE, load
# statistics) and the tof-client / tof-loadgen command-line tools.

# grpc.health.v1: Debian's gRPC does not ship health.proto; generate the
# stubs (used by the client and the service tests) from the copy in proto/.
set(TOF_HEALTH_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${TOF_HEALTH_GEN_DIR})
set(TOF_HEALTH_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/proto/grpc/health/v1/health.proto)
set(TOF_HEALTH_OUTS
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.pb.cc
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.pb.h
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.grpc.pb.cc
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.grpc.pb.h)
add_custom_command(
  OUTPUT ${TOF_HEALTH_OUTS}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/proto
    --cpp_out=${TOF_HEALTH_GEN_DIR}
    --grpc_out=${TOF_HEALTH_GEN_DIR}
    --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
    ${TOF_HEALTH_PROTO}
  DEPENDS ${TOF_HEALTH_PROTO}
  COMMENT "protoc grpc/health/v1/health.proto (client)")
add_library(tof_client_health_proto STATIC
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.pb.cc
  ${TOF_HEALTH_GEN_DIR}/grpc/health/v1/health.grpc.pb.cc)
target_compile_options(tof_client_health_proto PRIVATE -w)
target_include_directories(tof_client_health_proto PUBLIC
  $<BUILD_INTERFACE:${TOF_HEALTH_GEN_DIR}>)
target_link_libraries(tof_client_health_proto PUBLIC
  protobuf::libprotobuf gRPC::grpc++)

add_library(tof_client STATIC
  src/async_stream_runner.cc
  src/calibration_sweep.cc
  src/channel.cc
  src/depth_output.cc
  src/health.cc
  src/latency_stats.cc
  src/load_options.cc
  src/load_report.cc
  src/message_file.cc
  src/path_rmse.cc
  src/progress.cc
  src/recording.cc
  src/simulated_camera.cc
  src/stream_options.cc
  src/stream_ledger.cc
  src/stream_runner.cc
  src/target_policy.cc
)
target_include_directories(tof_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_client
  PUBLIC tof_proto tof_wire tof_sim tof_io tof_core
  PRIVATE tof_client_health_proto nlohmann_json::nlohmann_json)

add_executable(tof-client
  tools/tof_client_main.cc
  tools/cli_common.cc
  tools/cmd_calib.cc
  tools/cmd_health.cc
  tools/cmd_replay.cc
  tools/cmd_stream.cc
  tools/stream_session.cc
  tools/sim_flags.cc
)
target_link_libraries(tof-client PRIVATE tof_client CLI11::CLI11)

add_executable(tof-loadgen
  tools/tof_loadgen_main.cc
  tools/cli_common.cc
  tools/sim_flags.cc
)
target_link_libraries(tof-loadgen PRIVATE tof_client CLI11::CLI11
  nlohmann_json::nlohmann_json)
