vte_add_test(trajectory_dataset_test SOURCES trajectory_dataset_test.cc LIBS vte_data LABELS unit)
# It tampers with files through vte_data's internal HDF5 layer.
target_include_directories(trajectory_dataset_test PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(trajectory_dataset_test PRIVATE ${HDF5_C_LIBRARIES})

# Runs python3 + h5py; skips (with a message) when they are missing.
vte_add_test(h5py_interop_test SOURCES h5py_interop_test.cc LIBS vte_data LABELS unit)
