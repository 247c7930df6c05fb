# tof_proto: generated C++ for proto/tof/v1/*.proto (messages + gRPC stubs).
set(TOF_PROTO_FILES
  tof/v1/array.proto
  tof/v1/sensor.proto
  tof/v1/reconstruction.proto
  tof/v1/calibration.proto
)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})

set(TOF_PROTO_SOURCES)
foreach(proto ${TOF_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  set(outs
    ${GEN_DIR}/${base}.pb.cc ${GEN_DIR}/${base}.pb.h
    ${GEN_DIR}/${base}.grpc.pb.cc ${GEN_DIR}/${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${GEN_DIR}
      --grpc_out=${GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}")
  list(APPEND TOF_PROTO_SOURCES ${GEN_DIR}/${base}.pb.cc ${GEN_DIR}/${base}.grpc.pb.cc)
endforeach()

add_library(tof_proto STATIC ${TOF_PROTO_SOURCES})
# Generated code is not ours to warn about.
target_compile_options(tof_proto PRIVATE -w)
target_include_directories(tof_proto PUBLIC $<BUILD_INTERFACE:${GEN_DIR}>)
target_link_libraries(tof_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
add_subdirectory(wire)
