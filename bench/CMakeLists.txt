# Benchmark programs: built by default, never run by the test command (`ctest` does not list them).
# Their shared pieces (timing, report formats) and the studies of `umbrella-fab bench` live in
# bench/studies (umbrella::studies).
add_executable(bench_deploy bench_deploy.cpp)
target_link_libraries(bench_deploy PRIVATE umbrella::studies umbrella::simulate umbrella::design umbrella::core umbrella_deps::cholmod)
target_compile_definitions(bench_deploy PRIVATE UMBRELLA_DATA_DIR="${PROJECT_SOURCE_DIR}/data/reference")
umbrella_set_warnings(bench_deploy)

add_executable(bench_export bench_export.cpp)
target_link_libraries(bench_export PRIVATE umbrella::studies umbrella::fab umbrella::design umbrella::core)
target_compile_definitions(bench_export PRIVATE UMBRELLA_DATA_DIR="${PROJECT_SOURCE_DIR}/data/reference")
umbrella_set_warnings(bench_export)

add_executable(bench_cost_growth bench_cost_growth.cpp)
target_link_libraries(bench_cost_growth PRIVATE umbrella::studies umbrella::simulate umbrella::design umbrella::io umbrella::core
  umbrella_deps::cholmod)
target_compile_definitions(bench_cost_growth PRIVATE UMBRELLA_DATA_DIR="${PROJECT_SOURCE_DIR}/data/reference"
  UMBRELLA_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
umbrella_set_warnings(bench_cost_growth)
