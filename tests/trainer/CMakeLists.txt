# The trainer's commands run as processes, the way users run them.
vte_add_test(pipeline_test SOURCES pipeline_test.cc LIBS vte_bundle vte_data LABELS integration TIMEOUT 600)
target_compile_definitions(pipeline_test PRIVATE VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(pipeline_test vte-trainer)
vte_add_test(milestone_command_test TORCH SOURCES milestone_command_test.cc LIBS vte_train LABELS integration)
target_compile_definitions(milestone_command_test PRIVATE VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(milestone_command_test vte-trainer)
