# data: HDF5 trajectory datasets (D4RL layout). HDF5 stays private: only
# vte/data sources include <hdf5.h>.
add_library(vte_data STATIC
  data/trajectory_dataset.cc
  data/hdf5_io.cc
)
target_link_libraries(vte_data PUBLIC vte_util PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(vte_data PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(vte_data PRIVATE ${HDF5_C_DEFINITIONS})
target_compile_options(vte_data PRIVATE ${VTE_WARNINGS})
