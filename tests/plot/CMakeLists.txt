vte_add_test(plot_test SOURCES plot_test.cc LIBS vte_plot LABELS unit)
