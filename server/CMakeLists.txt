# vte-server. Bundles load through vte::Bundle::Load (vte/models/bundle.cc in
# vte_nn); until that file exists only the test server (tests/serving),
# which loads tiny test bundles, is built.
if(EXISTS ${PROJECT_SOURCE_DIR}/vte/models/bundle.cc)
  add_executable(vte-server main.cc)
  target_include_directories(vte-server PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(vte-server PRIVATE vte_serving vte_nn)
  target_compile_options(vte-server PRIVATE ${VTE_WARNINGS})
endif()
