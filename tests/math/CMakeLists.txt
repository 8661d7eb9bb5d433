vte_add_test(clustering_test SOURCES clustering_test.cc LIBS vte_math LABELS unit)
vte_add_test(tsne_test SOURCES tsne_test.cc LIBS vte_math LABELS unit)
vte_add_test(pca_test SOURCES pca_test.cc LIBS vte_math LABELS unit)
vte_add_test(wasserstein_test SOURCES wasserstein_test.cc LIBS vte_math LABELS unit)
