vte_add_test(report_section_test SOURCES report_section_test.cc LIBS vte_report LABELS unit)
vte_add_test(imitation_summary_test SOURCES imitation_summary_test.cc LIBS vte_report LABELS unit)
vte_add_test(paper_numbers_test SOURCES paper_numbers_test.cc LIBS vte_report LABELS unit)
vte_add_test(ood_report_test SOURCES ood_report_test.cc LIBS vte_report LABELS unit)
