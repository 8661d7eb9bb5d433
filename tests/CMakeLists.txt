# Tests mirror the core library; labels: unit (fast, in-process),
# integration (real processes / sockets), slow (training runs).
include(GoogleTest)

# vte_add_test(name SOURCES a.cc b.cc LIBS x y LABELS unit [TIMEOUT s])
function(vte_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${VTE_WARNINGS})
  # (a second ENVIRONMENT entry would be split off by the ';' list syntax)
  target_compile_definitions(${name} PRIVATE VTE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
               ENVIRONMENT "VTE_SHARED_DIR=${VTE_SHARED_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

# ../shared holds the reference models for the conformance test; absent in a
# user's clone, where those tests skip with a message.
get_filename_component(VTE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

add_subdirectory(data)
add_subdirectory(env)
add_subdirectory(util)
add_subdirectory(rl)
add_subdirectory(models)
add_subdirectory(math)
add_subdirectory(search)
add_subdirectory(serving)
add_subdirectory(trainer)
add_subdirectory(deploy)
