# Deployment checks (hooked in by tests/CMakeLists.txt: add_subdirectory(deploy)).
#  - deploy.validate: parses every manifest, dashboard and config in deploy/
#    and checks the fields that matter (deploy/validate.py); Compose schema via
#    docker-compose, Prometheus config and rules via promtool.
#  - deploy.validate_mutations: seeded defects must each fail validation.
#  - deploy.prometheus_e2e: a real Prometheus scrapes a real tof-server while
#    tof-client streams frames; the frame counter read back through
#    Prometheus' HTTP API must equal the frames sent.
# Debian's python3 carries python3-yaml (scripts/setup.sh); prefer it over
# any other python3 on PATH.
find_program(TOF_DEPLOY_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TOF_DEPLOY_PYTHON3)
  find_program(TOF_DEPLOY_PYTHON3 NAMES python3)
endif()
find_program(TOF_PROMETHEUS NAMES prometheus)
if(NOT TOF_DEPLOY_PYTHON3)
  message(WARNING "python3 not found: the deploy tests are not registered")
  return()
endif()

add_test(NAME deploy.validate
  COMMAND ${TOF_DEPLOY_PYTHON3} ${PROJECT_SOURCE_DIR}/deploy/validate.py
          --require-tools --server-src ${PROJECT_SOURCE_DIR}/server)
set_tests_properties(deploy.validate PROPERTIES LABELS "deploy" TIMEOUT 120)

add_test(NAME deploy.validate_mutations
  COMMAND ${TOF_DEPLOY_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/validate_mutations.py
          ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.validate_mutations PROPERTIES LABELS "deploy" TIMEOUT 300)

if(TARGET tof-server AND TARGET tof-client)
  if(NOT TOF_PROMETHEUS)
    # Registered anyway: the script fails with a message naming the package.
    set(TOF_PROMETHEUS prometheus)
  endif()
  add_test(NAME deploy.prometheus_e2e
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_e2e.sh
            --server $<TARGET_FILE:tof-server>
            --client $<TARGET_FILE:tof-client>
            --prometheus ${TOF_PROMETHEUS}
            --python ${TOF_DEPLOY_PYTHON3}
            --validate ${PROJECT_SOURCE_DIR}/deploy/validate.py)
  set_tests_properties(deploy.prometheus_e2e PROPERTIES
    LABELS "deploy;e2e" TIMEOUT 180 RUN_SERIAL TRUE)

  add_test(NAME deploy.mtls_probe
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mtls_probe.sh
            --server $<TARGET_FILE:tof-server>
            --client $<TARGET_FILE:tof-client>
            --python ${TOF_DEPLOY_PYTHON3}
            --overlay ${PROJECT_SOURCE_DIR}/deploy/k8s/overlays/mtls/deployment-mtls.yaml)
  set_tests_properties(deploy.mtls_probe PROPERTIES LABELS "deploy;e2e" TIMEOUT 120)
endif()
