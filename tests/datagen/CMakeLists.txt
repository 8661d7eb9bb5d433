vte_add_test(collection_test TORCH SOURCES collection_test.cc LIBS vte_datagen LABELS unit)
vte_add_test(level_targets_test TORCH SOURCES level_targets_test.cc LIBS vte_datagen LABELS unit)
