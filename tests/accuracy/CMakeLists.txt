# Accuracy tests: unit tests of the Cramer-Rao bound and the polishing stage
# (label unit), and Monte Carlo checks of the estimators (label accuracy).
tof_add_test(crlb_test
  SOURCES crlb_test.cc
  LIBS tof_core)
tof_add_test(path_polish_test
  SOURCES path_polish_test.cc
  LIBS tof_core)
