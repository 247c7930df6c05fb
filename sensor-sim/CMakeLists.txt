# tof_io: .npy read/write and PNG images (depth maps, previews). Used by the
# simulator, the client and the tools.
add_library(tof_io STATIC
  src/io/npy.cc
  src/io/png.cc
)
target_include_directories(tof_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tof_io PUBLIC tof_core PRIVATE PNG::PNG)
