# Sanitizer and fuzzing builds. Included by the top-level CMakeLists.txt
# before any target is defined, so the flags reach every target.
#
# TOF_SANITIZE: "address,undefined" (AddressSanitizer + LeakSanitizer +
#   UndefinedBehaviorSanitizer) or "thread" (ThreadSanitizer); empty = off.
#   Compiles and links every target with -fsanitize=<value>
#   -fno-omit-frame-pointer -g; undefined behaviour is not recoverable
#   (-fno-sanitize-recover=undefined), so the first report ends the process.
#   GCC and clang both work; choose the optimisation with CMAKE_BUILD_TYPE
#   (scripts/test-sanitized.sh uses -O1).
# TOF_FUZZ: builds the libFuzzer targets of tests/fuzz (clang only).
#   Instruments every target for coverage (-fsanitize=fuzzer-no-link) and
#   defaults TOF_SANITIZE to address,undefined. With TOF_FUZZ off the same
#   targets are built as replay drivers (tests/fuzz/replay_main.cc) whose
#   ctest tests run the regression and seed inputs.

set(TOF_SANITIZE "" CACHE STRING
  "Sanitizers for every target: address,undefined | thread | empty (off)")
set_property(CACHE TOF_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")
option(TOF_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

if(TOF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOF_FUZZ needs clang (libFuzzer), e.g. "
      "-DCMAKE_CXX_COMPILER=clang++-14; this is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(TOF_SANITIZE STREQUAL "")
    set(TOF_SANITIZE "address,undefined" CACHE STRING
      "Sanitizers for every target: address,undefined | thread | empty (off)"
      FORCE)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(NOT TOF_SANITIZE STREQUAL "")
  if(NOT TOF_SANITIZE MATCHES "^(address,undefined|thread)$")
    message(FATAL_ERROR "TOF_SANITIZE must be address,undefined or thread "
      "(or empty); got '${TOF_SANITIZE}'")
  endif()
  set(TOF_SANITIZE_FLAGS -fsanitize=${TOF_SANITIZE} -fno-omit-frame-pointer -g)
  if(TOF_SANITIZE MATCHES "undefined")
    list(APPEND TOF_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${TOF_SANITIZE_FLAGS})
  add_link_options(-fsanitize=${TOF_SANITIZE})
  message(STATUS "TOF_SANITIZE: ${TOF_SANITIZE_FLAGS}")
endif()
