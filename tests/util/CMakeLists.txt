vte_add_test(cli_test SOURCES cli_test.cc LIBS vte_util LABELS unit)
vte_add_test(file_util_test SOURCES file_util_test.cc LIBS vte_util LABELS unit)
vte_add_test(version_folders_test SOURCES version_folders_test.cc LIBS vte_util LABELS unit)
vte_add_test(child_process_test SOURCES child_process_test.cc
  LIBS vte_test_util vte_util LABELS unit)
vte_add_test(spare_cores_test SOURCES spare_cores_test.cc LIBS vte_util LABELS unit)
