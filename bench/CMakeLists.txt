# Google Benchmark programs (libbenchmark-dev). Results and commands go to bench/RESULTS.md.
find_package(benchmark REQUIRED)
foreach(bench bench_data bench_geometry bench_cluster)
  add_executable(${bench} ${bench}.cpp)
  target_link_libraries(${bench} PRIVATE teflow_core benchmark::benchmark)
  teflow_set_warnings(${bench})
  teflow_use_torch_pch(${bench})
  target_compile_definitions(${bench} PRIVATE TEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# Side-by-side check of HDBSCAN against reference labels computed outside the project.
add_executable(hdbscan_parity hdbscan_parity.cpp)
target_link_libraries(hdbscan_parity PRIVATE teflow_core)
teflow_set_warnings(hdbscan_parity)
teflow_use_torch_pch(hdbscan_parity)
