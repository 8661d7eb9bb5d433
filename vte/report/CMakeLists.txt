# report: the generated sections of the markdown reports (the evaluation
# section, the imitation summary tables), the paper's figures they are set
# beside, and the reports of the OOD evaluation and the perturbation study,
# with their figures.
vte_add_library(vte_report TORCH
  SOURCES report_section.cc imitation_summary.cc paper_numbers.cc
          evaluation_report.cc ood_report.cc perturbation_report.cc
  DEPS vte_eval vte_bundle vte_servable vte_plot vte_data vte_env vte_util
       vte_proto)
