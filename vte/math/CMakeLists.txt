# math: torch-free numerics: K-Means, Hungarian assignment, t-SNE, PCA,
# Wasserstein distances, and the statistics of the OOD scores.
vte_add_library(vte_math
  SOURCES clustering.cc point_set.cc tsne.cc pca.cc wasserstein.cc
          ood_statistics.cc
  DEPS vte_util vte_proto)
