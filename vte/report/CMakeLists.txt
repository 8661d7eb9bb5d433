# report: the generated sections of the markdown reports and the imitation
# summary tables, and the paper's figures they are set beside.
vte_add_library(vte_report
  SOURCES report_section.cc imitation_summary.cc paper_numbers.cc
  DEPS vte_env vte_util vte_proto)
