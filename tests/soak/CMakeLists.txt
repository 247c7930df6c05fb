# The client side of scripts/soak.sh, and its 60 s variant in ctest.
add_executable(tof-soak-driver soak_driver.cc)
target_link_libraries(tof-soak-driver PRIVATE tof_client CLI11::CLI11)

add_test(NAME soak_60s
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh 1 --build-dir ${PROJECT_BINARY_DIR})
set_tests_properties(soak_60s PROPERTIES LABELS "soak" TIMEOUT 300 RUN_SERIAL TRUE)
