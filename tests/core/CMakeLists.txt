# core unit tests

# Performance work: fast-path equivalence tests (append below).
tof_add_test(core_fast_matrix_pencil_test SOURCES fast_matrix_pencil_test.cc LIBS tof_core)
tof_add_test(core_fast_pipeline_test SOURCES fast_pipeline_test.cc LIBS tof_core)
