# Benchmarks.

# env_bench: LocomotionEnv::Step versus a bare MuJoCo loop (bench/run.sh).
add_executable(env_bench env_bench.cc)
target_include_directories(env_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(env_bench PRIVATE vte_env vte_util)
target_compile_options(env_bench PRIVATE ${VTE_WARNINGS})
