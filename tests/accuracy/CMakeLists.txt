# Accuracy tests: unit tests of the Cramer-Rao bound and the polishing stage
# (label unit), and Monte Carlo checks of the estimators (label accuracy).
tof_add_test(crlb_test
  SOURCES crlb_test.cc
  LIBS tof_core)
tof_add_test(path_polish_test
  SOURCES path_polish_test.cc
  LIBS tof_core)
tof_add_test(crlb_efficiency_test
  SOURCES crlb_efficiency_test.cc
  LIBS tof_accuracy
  LABELS accuracy)
# Quick fixed-seed variants of the harness's experiments.
tof_add_test(accuracy_trends_test
  SOURCES trends_test.cc
  LIBS tof_accuracy
  LABELS accuracy)
target_include_directories(accuracy_trends_test PRIVATE
  ${PROJECT_SOURCE_DIR}/accuracy/src)
