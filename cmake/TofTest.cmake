include(GoogleTest)

# tof_add_test(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <labels...>]
#              [SERIAL])
# Builds one GoogleTest binary and registers each of its tests with CTest.
# Every test gets the label "unit" unless LABELS says otherwise. SERIAL:
# ctest runs its tests alone (RUN_SERIAL), for tests that measure the
# machine (RSS, timing) and must not share it with others. A test that calls
# GTEST_SKIP (e.g. a kernel variant this CPU cannot run) is reported by ctest
# as skipped, in its summary, not as passed.
function(tof_add_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  set(serial FALSE)
  if(ARG_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    PROPERTIES LABELS "${ARG_LABELS}" RUN_SERIAL ${serial}
               SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
    DISCOVERY_TIMEOUT 60)
endfunction()
