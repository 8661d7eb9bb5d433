# Neighbour search, the bundle's search index file and the OOD score math.
vte_add_test(search_test SOURCES neighbor_search_test.cc ood_score_test.cc
  LIBS vte_search LABELS unit)
