# The three ways a target is declared in this tree, so that every library,
# program and test gets the same include root, warnings and (for the torch
# ones) the shared precompiled header.
#
#   vte_add_library(name [TORCH] SOURCES a.cc ... [DEPS x ...] [PRIVATE_DEPS y ...])
#   vte_add_binary(name [TORCH] SOURCES main.cc ... [DEPS x ...])
#   vte_add_test(name [TORCH] SOURCES a_test.cc ... LIBS x ... LABELS unit [TIMEOUT s])
#
# TORCH links libtorch and reuses vte_torch_pch (vte/nn/CMakeLists.txt): a
# PCH is used only when the defines and flags match, and compiling
# <torch/torch.h> costs ~14 s and 1.1 GB per file otherwise.

function(_vte_common name torch)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${VTE_WARNINGS})
  if(torch)
    target_link_libraries(${name} PUBLIC ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
    target_precompile_headers(${name} REUSE_FROM vte_torch_pch)
  endif()
endfunction()

function(vte_add_library name)
  cmake_parse_arguments(L "TORCH" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${L_SOURCES})
  target_link_libraries(${name} PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
  _vte_common(${name} "${L_TORCH}")
endfunction()

function(vte_add_binary name)
  cmake_parse_arguments(B "TORCH" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_DEPS})
  _vte_common(${name} "${B_TORCH}")
endfunction()

# Tests run with VTE_SOURCE_DIR defined (the tree's testdata and configs) and
# VTE_SHARED_DIR in the environment (../shared, absent in a user's clone:
# the tests that read it skip with a message).
function(vte_add_test name)
  cmake_parse_arguments(T "TORCH" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  _vte_common(${name} "${T_TORCH}")
  target_compile_definitions(${name} PRIVATE VTE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
               ENVIRONMENT "VTE_SHARED_DIR=${VTE_SHARED_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()
