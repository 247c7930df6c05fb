# tof_wire: the one place where proto <-> core conversions live. Server and
# client both link it.
add_library(tof_wire STATIC
  src/array_codec.cc
  src/calibration_codec.cc
  src/depth_result_codec.cc
  src/enums.cc
  src/raw_frame_codec.cc
  src/resident_message_buffers.cc
  src/stream_config.cc
)
target_include_directories(tof_wire PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_wire PUBLIC tof_proto tof_core)
