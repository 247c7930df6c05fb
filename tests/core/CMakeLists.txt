# Core unit tests.
tof_add_test(core_estimator_test SOURCES estimator_test.cc LIBS tof_core)
tof_add_test(core_frequency_plan_test SOURCES frequency_plan_test.cc LIBS tof_core)
tof_add_test(core_decode_test SOURCES decode_test.cc LIBS tof_core)
tof_add_test(core_self_compensation_test SOURCES self_compensation_test.cc LIBS tof_core)
tof_add_test(core_cadzow_test SOURCES cadzow_test.cc LIBS tof_core)
tof_add_test(core_pipeline_test SOURCES pipeline_test.cc LIBS tof_core)

# Performance work: fast-path equivalence tests (append below).
tof_add_test(core_fast_matrix_pencil_test SOURCES fast_matrix_pencil_test.cc LIBS tof_core)
tof_add_test(core_fast_pipeline_test SOURCES fast_pipeline_test.cc LIBS tof_core)
tof_add_test(core_fast_polish_test SOURCES fast_polish_test.cc LIBS tof_core)
tof_add_test(core_fast_mp_atan2_test SOURCES fast_mp_atan2_test.cc LIBS tof_core)
tof_add_test(core_kernel_isa_test SOURCES kernel_isa_test.cc LIBS tof_core)
# Compiled like the kernel variants (core/CMakeLists.txt).
set_source_files_properties(fast_mp_atan2_test.cc PROPERTIES COMPILE_OPTIONS
  "-fno-math-errno;-ffp-contract=fast;-Wno-psabi")
