vte_add_test(collection_test TORCH SOURCES collection_test.cc LIBS vte_datagen LABELS unit)
