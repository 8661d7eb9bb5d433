vte_add_test(cli_test SOURCES cli_test.cc LIBS vte_util LABELS unit)
vte_add_test(plot_test SOURCES plot_test.cc LIBS vte_util LABELS unit)
vte_add_test(report_section_test SOURCES report_section_test.cc LIBS vte_util LABELS unit)
vte_add_test(file_util_test SOURCES file_util_test.cc LIBS vte_util LABELS unit)
