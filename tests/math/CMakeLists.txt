vte_add_test(clustering_test SOURCES clustering_test.cc LIBS vte_math LABELS unit)
