# plot: torch-free SVG charts (curves, scatter maps, heat maps), used by the
# training loops' learning curves and by the reports.
vte_add_library(vte_plot SOURCES plot.cc DEPS vte_util)
