# util: the torch-free base layer: CLI flags, files, CSV logs, progress lines,
# child processes and a loopback HTTP GET (the tests and benchmarks),
# version folders, build provenance.

# Provenance: the commit the binaries were configured from.
execute_process(COMMAND git describe --always --dirty
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE VTE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT VTE_GIT_COMMIT)
  set(VTE_GIT_COMMIT unknown)
endif()
configure_file(build_info.cc.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc @ONLY)

vte_add_library(vte_util
  SOURCES ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc cli.cc file_util.cc
          version_folders.cc progress.cc csv_writer.cc malloc_tuning.cc
          spare_cores.cc
          child_process.cc http_get.cc
  DEPS absl::status absl::statusor absl::strings absl::str_format absl::span
       absl::time vte_proto)
