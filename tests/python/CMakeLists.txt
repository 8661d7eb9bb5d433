# The Python SDK (python/vte_client) against a real vte-server, with pytest
# on Debian's /usr/bin/python3 (python3-pytest, python3-grpcio,
# python3-numpy). The SDK runs from the source tree, its gRPC stubs from
# the build tree: the custom command below generates them into
# ${CMAKE_BINARY_DIR}/python/vte_client/_proto (target vte_python_stubs,
# part of `all`), and the test puts both folders on PYTHONPATH, so nothing
# is installed. run_pytest.py exits 77 (skipped) without pytest and fails
# when pytest collected no test.
set(VTE_SYSTEM_PYTHON /usr/bin/python3)
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)

set(VTE_PYTHON_STUBS_DIR ${CMAKE_BINARY_DIR}/python/vte_client/_proto)
file(GLOB VTE_PYTHON_STUB_PROTOS CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/proto/vte/v1/*.proto)
add_custom_command(
  OUTPUT ${VTE_PYTHON_STUBS_DIR}/vte_service_pb2.py
         ${VTE_PYTHON_STUBS_DIR}/vte_service_pb2_grpc.py
  COMMAND ${VTE_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/python/generate_stubs.py
          --proto_root ${PROJECT_SOURCE_DIR}/proto --out ${VTE_PYTHON_STUBS_DIR}
          --protoc ${Protobuf_PROTOC_EXECUTABLE}
          --grpc_python_plugin ${GRPC_PYTHON_PLUGIN}
  DEPENDS ${PROJECT_SOURCE_DIR}/python/generate_stubs.py ${VTE_PYTHON_STUB_PROTOS}
  COMMENT "Generating the Python SDK's gRPC stubs"
  VERBATIM)
add_custom_target(vte_python_stubs ALL
  DEPENDS ${VTE_PYTHON_STUBS_DIR}/vte_service_pb2.py
          ${VTE_PYTHON_STUBS_DIR}/vte_service_pb2_grpc.py)

add_test(NAME python_sdk
  COMMAND ${VTE_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.py
          ${CMAKE_CURRENT_SOURCE_DIR}
          --vte_server $<TARGET_FILE:vte-server>
          --trainer $<TARGET_FILE:vte-trainer>
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(python_sdk PROPERTIES
  LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
