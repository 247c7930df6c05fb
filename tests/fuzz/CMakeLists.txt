# Fuzz targets, one per untrusted entry point (README.md in this folder).
#
# TOF_FUZZ on (clang, scripts/fuzz.sh): fuzz_<target> is a libFuzzer binary.
# TOF_FUZZ off (every ordinary build): fuzz_<target> is the same target file
# linked with replay_main.cc. Either way ctest runs it once over
# regressions/<target>/ and the seeds tof-fuzz-seeds writes (test
# fuzz_<target>, label unit; libFuzzer binaries with -runs=0).

set(TOF_FUZZ_TARGETS
  reconstruct_stream
  reconstruct_frame
  calibration
  build_from_sweep
  server_options
  npy
  recording
)

add_library(tof_fuzz_support STATIC
  delimited_messages.cc
  fuzz_input.cc
  reconstruction_harness.cc
  synthetic_sweep.cc
)
target_include_directories(tof_fuzz_support PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(tof_fuzz_support PUBLIC tof_server tof_wire tof_core)

# tof-fuzz-seeds OUT_DIR: the seed corpus of every target.
add_executable(tof-fuzz-seeds make_seeds.cc)
target_link_libraries(tof-fuzz-seeds PRIVATE tof_fuzz_support tof_client tof_io)

set(TOF_FUZZ_SEED_DIR ${CMAKE_CURRENT_BINARY_DIR}/seeds)
add_test(NAME fuzz_seeds COMMAND tof-fuzz-seeds ${TOF_FUZZ_SEED_DIR})
set_tests_properties(fuzz_seeds PROPERTIES
  LABELS unit FIXTURES_SETUP tof_fuzz_seeds)

foreach(target ${TOF_FUZZ_TARGETS})
  set(binary fuzz_${target})
  if(TOF_FUZZ)
    add_executable(${binary} ${target}_fuzzer.cc)
    target_link_options(${binary} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${binary} ${target}_fuzzer.cc replay_main.cc)
  endif()
  target_link_libraries(${binary} PRIVATE tof_fuzz_support tof_client tof_io)

  set(inputs ${TOF_FUZZ_SEED_DIR}/${target})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  if(EXISTS ${regressions})
    list(PREPEND inputs ${regressions})
  endif()
  if(TOF_FUZZ)
    add_test(NAME ${binary}
      COMMAND ${binary} -runs=0 -rss_limit_mb=2048 ${inputs})
  else()
    add_test(NAME ${binary} COMMAND ${binary} ${inputs})
  endif()
  set_tests_properties(${binary} PROPERTIES
    LABELS unit FIXTURES_REQUIRED tof_fuzz_seeds TIMEOUT 120)
endforeach()
