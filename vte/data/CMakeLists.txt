# data: HDF5 trajectory datasets (D4RL layout). HDF5 stays private: only
# vte/data sources include <hdf5.h>.
vte_add_library(vte_data
  SOURCES trajectory_dataset.cc hdf5_io.cc dataset_import.cc
  DEPS vte_util
  PRIVATE_DEPS ${HDF5_C_LIBRARIES})
target_include_directories(vte_data PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(vte_data PRIVATE ${HDF5_C_DEFINITIONS})
