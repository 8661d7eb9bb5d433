# Deployment tests: the Dockerfile's runtime package list against the built
# programs, the compose file and the Kubernetes manifests against the server
# config, the real Prometheus scraping a real vte-server, and scripts/demo.sh
# end to end. Python tests run on Debian's /usr/bin/python3 (python3-yaml);
# exit code 77 means skipped.
set(VTE_SYSTEM_PYTHON /usr/bin/python3)

# The tests that serve a model make an untrained but real one with
# `vte-trainer untrained-bundle`.

add_test(NAME deploy_manifests
  COMMAND ${VTE_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/manifests_test.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_manifests PROPERTIES LABELS unit TIMEOUT 60)

add_test(NAME deploy_runtime_packages
  COMMAND ${VTE_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/runtime_packages_test.py
          --source ${PROJECT_SOURCE_DIR}
          --binary $<TARGET_FILE:vte-trainer> --binary $<TARGET_FILE:vte-server>
          --binary $<TARGET_FILE:vte-client>)
set_tests_properties(deploy_runtime_packages PROPERTIES LABELS unit TIMEOUT 120)

add_test(NAME deploy_prometheus_smoke
  COMMAND ${VTE_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_smoke_test.py
          --source ${PROJECT_SOURCE_DIR} --server $<TARGET_FILE:vte-server>
          --client $<TARGET_FILE:vte-client>
          --trainer $<TARGET_FILE:vte-trainer>)
set_tests_properties(deploy_prometheus_smoke PROPERTIES
  LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)

# scripts/demo.sh on the shipped bundles (skipped while none is shipped)
add_test(NAME deploy_demo COMMAND ${PROJECT_SOURCE_DIR}/scripts/demo.sh)
set_tests_properties(deploy_demo PROPERTIES
  LABELS integration TIMEOUT 900 SKIP_RETURN_CODE 77
  ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR};VTE_DEMO_BUILD=0;VTE_DEMO_DATA=${CMAKE_BINARY_DIR}/deploy_demo_data")

# scripts/demo.sh on an untrained Hopper bundle with demonstrations made
# from level policies picked from the committed SAC milestone
add_test(NAME deploy_demo_untrained
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_untrained_test.sh
          ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:vte-trainer>)
set_tests_properties(deploy_demo_untrained PROPERTIES
  LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77)

