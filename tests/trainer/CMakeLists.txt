# The trainer's commands run as processes, the way users run them.
vte_add_test(pipeline_test SOURCES pipeline_test.cc LIBS vte_bundle vte_serving vte_data LABELS integration TIMEOUT 600)
target_compile_definitions(pipeline_test PRIVATE VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(pipeline_test vte-trainer)
vte_add_test(milestone_command_test TORCH SOURCES milestone_command_test.cc LIBS vte_train LABELS integration)
target_compile_definitions(milestone_command_test PRIVATE VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(milestone_command_test vte-trainer)
# vte-trainer import on D4RL / Minari files written with h5py (pytest on
# Debian's /usr/bin/python3: python3-pytest, python3-h5py, python3-numpy).
add_test(NAME trainer_import
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/python/run_pytest.py
          ${CMAKE_CURRENT_SOURCE_DIR}/import --trainer $<TARGET_FILE:vte-trainer>)
set_tests_properties(trainer_import PROPERTIES LABELS integration TIMEOUT 300
  SKIP_RETURN_CODE 77 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
vte_add_test(distributed_stage_test TORCH SOURCES distributed_stage_test.cc
  LIBS vte_models vte_data vte_bundle_fixture LABELS integration TIMEOUT 600)
target_compile_definitions(distributed_stage_test PRIVATE VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(distributed_stage_test vte-trainer)
