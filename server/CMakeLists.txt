# tof_server: the gRPC services, sessions, calibration store, metrics,
# options and logging; tof-server: the thin binary around it.
add_library(tof_server STATIC
  src/auth.cc
  src/calibration_service.cc
  src/calibration_store.cc
  src/calibration_store_factory.cc
  src/directory_calibration_store.cc
  src/file_system.cc
  src/grpc_status.cc
  src/in_flight_budget.cc
  src/logging.cc
  src/memory_limit.cc
  src/metrics.cc
  src/options.cc
  src/postgres_calibration_store.cc
  src/postgres_connection.cc
  src/raw_messages.cc
  src/reconstruction_service.cc
  src/session.cc
  src/tof_server.cc
)
target_include_directories(tof_server PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_server
  PUBLIC tof_wire tof_core tof_proto gRPC::grpc++ gRPC::grpc++_reflection
         spdlog::spdlog prometheus-cpp::core prometheus-cpp::pull
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::LIBPQ)
target_compile_definitions(tof_server PRIVATE TOF_VERSION="${PROJECT_VERSION}")

add_executable(tof-server src/main.cc)
target_link_libraries(tof-server PRIVATE tof_server)
