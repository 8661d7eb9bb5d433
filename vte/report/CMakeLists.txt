# report: the generated sections of the markdown reports and the imitation
# summary tables.
vte_add_library(vte_report
  SOURCES report_section.cc imitation_summary.cc
  DEPS vte_util)
