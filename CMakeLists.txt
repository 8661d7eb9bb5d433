cmake_minimum_required(VERSION 3.25)
project(vte VERSION 0.1.0 LANGUAGES C CXX)

# Variational Trajectory Encoding: trainer, gRPC server and client.
# Every dependency comes from Debian bookworm (scripts/install-deps.sh).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")

option(VTE_USE_CCACHE "compile through ccache when it is installed" ON)
if(VTE_USE_CCACHE)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    # ccache skips every compile that uses the torch precompiled header
    # unless told that the PCH's defines and timestamps may be trusted, and
    # GCC must name the PCH in its preprocessed output (-fpch-preprocess);
    # CCACHE_BASEDIR and CCACHE_NOHASHDIR make hits independent of where the
    # tree and its build folder are (worktrees share one cache; only the
    # working directory recorded in the debug info may then be another's).
    set(VTE_CCACHE_ENV
        CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
        CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env ${VTE_CCACHE_ENV} ${CCACHE_PROGRAM})
    set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env ${VTE_CCACHE_ENV} ${CCACHE_PROGRAM})
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      add_compile_options(-fpch-preprocess)
    endif()
  endif()
endif()

find_package(Threads REQUIRED)
find_package(Torch REQUIRED)
find_package(mujoco REQUIRED)
find_package(Protobuf CONFIG QUIET)
if(NOT Protobuf_FOUND)
  find_package(Protobuf REQUIRED)
endif()
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)  # TLS file checks (vte/serving/tls_files.cc)
find_package(absl CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GTest CONFIG REQUIRED)

# Warnings on for our code only (torch's own headers are system headers).
set(VTE_WARNINGS -Wall -Wextra)

include(CTest)
enable_testing()
include(GoogleTest)
include(cmake/vte_targets.cmake)

# ../shared holds the reference models for the conformance tests; absent in
# a user's clone, where those tests skip with a message.
get_filename_component(VTE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

add_subdirectory(proto)
add_subdirectory(vte)
add_subdirectory(trainer)
add_subdirectory(server)
add_subdirectory(client)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
