# Tests of tof_wire and the server (in-process gRPC).

# Client-side stubs the tests need but Debian does not ship: a
# wire-compatible subset of reflection here, and the standard
# health-checking protocol from the client's tof_client_health_proto.
set(TEST_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/protos)
set(TEST_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${TEST_GEN_DIR})
set(TEST_PROTO_SOURCES)
foreach(proto tof_testing/reflection_subset.proto)
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  set(outs
    ${TEST_GEN_DIR}/${base}.pb.cc ${TEST_GEN_DIR}/${base}.pb.h
    ${TEST_GEN_DIR}/${base}.grpc.pb.cc ${TEST_GEN_DIR}/${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc
      --proto_path=${TEST_PROTO_DIR}
      --cpp_out=${TEST_GEN_DIR}
      --grpc_out=${TEST_GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${TEST_PROTO_DIR}/${proto}
    DEPENDS ${TEST_PROTO_DIR}/${proto}
    COMMENT "protoc ${proto} (tests)")
  list(APPEND TEST_PROTO_SOURCES
    ${TEST_GEN_DIR}/${base}.pb.cc ${TEST_GEN_DIR}/${base}.grpc.pb.cc)
endforeach()
add_library(tof_test_protos STATIC ${TEST_PROTO_SOURCES})
target_compile_options(tof_test_protos PRIVATE -w)
target_include_directories(tof_test_protos PUBLIC $<BUILD_INTERFACE:${TEST_GEN_DIR}>)
target_link_libraries(tof_test_protos PUBLIC protobuf::libprotobuf gRPC::grpc++
  tof_client_health_proto)

tof_add_test(wire_test
  SOURCES wire_test.cc
  LIBS tof_wire)

tof_add_test(resident_message_buffers_test
  SOURCES resident_message_buffers_test.cc
  LIBS tof_wire)

tof_add_test(directory_calibration_store_test
  SOURCES directory_calibration_store_test.cc
  LIBS tof_server)

tof_add_test(server_test
  SOURCES server_test.cc
  LIBS tof_server tof_test_protos)

tof_add_test(auth_test
  SOURCES auth_test.cc
  LIBS tof_server)

tof_add_test(calibration_service_test
  SOURCES calibration_service_test.cc
  LIBS tof_server)

tof_add_test(tls_test
  SOURCES tls_test.cc
  LIBS tof_server)

tof_add_test(server_options_test
  SOURCES options_test.cc
  LIBS tof_server)

tof_add_test(server_binary_test
  SOURCES server_binary_test.cc
  LIBS tof_test_protos)
target_compile_definitions(server_binary_test PRIVATE
  TOF_SERVER_BINARY="$<TARGET_FILE:tof-server>")
add_dependencies(server_binary_test tof-server)

# Real tof-server processes sharing one calibration store.
foreach(replicas_test directory_replicas_test postgres_replicas_test)
  if(replicas_test STREQUAL postgres_replicas_test)
    set(replicas_labels database)
  else()
    set(replicas_labels e2e)
  endif()
  tof_add_test(${replicas_test}
    SOURCES ${replicas_test}.cc
    LIBS tof_server tof_test_protos
    LABELS ${replicas_labels})
  target_compile_definitions(${replicas_test} PRIVATE
    TOF_SERVER_BINARY="$<TARGET_FILE:tof-server>")
  add_dependencies(${replicas_test} tof-server)
endforeach()

# A real PostgreSQL 15 per test (tests/support/postgres_cluster.h).
tof_add_test(postgres_calibration_store_test
  SOURCES postgres_calibration_store_test.cc
  LIBS tof_server
  LABELS database)

tof_add_test(in_flight_budget_test
  SOURCES in_flight_budget_test.cc
  LIBS tof_server)

tof_add_test(memory_limit_test
  SOURCES memory_limit_test.cc
  LIBS tof_server)

tof_add_test(server_shutdown_test
  SOURCES server_shutdown_test.cc
  LIBS tof_server tof_test_protos)

tof_add_test(server_admission_test
  SOURCES server_admission_test.cc
  LIBS tof_server tof_test_protos)

# The real tof-server under 64 slow 1024 x 1024 streams: its RSS stays
# within --max-in-flight-bytes plus a constant (label memory, ~30 s).
tof_add_test(server_memory_test
  SOURCES server_memory_test.cc
  LIBS tof_server tof_test_protos
  LABELS memory
  SERIAL)
target_compile_definitions(server_memory_test PRIVATE
  TOF_SERVER_BINARY="$<TARGET_FILE:tof-server>")
add_dependencies(server_memory_test tof-server)

# RSS against the number of slow streams for any tof-server binary
# (scripts/memory-test.sh).
add_executable(slow-streams-rss slow_streams_rss_main.cc)
target_include_directories(slow-streams-rss PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(slow-streams-rss PRIVATE tof_server tof_test_protos CLI11::CLI11
  GTest::gtest)  # server_fixture.h's request builders check with EXPECT
