vte_add_test(search_test SOURCES neighbor_search_test.cc LIBS vte_search LABELS unit)
