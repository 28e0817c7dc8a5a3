# Google Benchmark programs (libbenchmark-dev). Results and commands go to bench/RESULTS.md.
find_package(benchmark REQUIRED)
add_executable(bench_data bench_data.cpp)
target_link_libraries(bench_data PRIVATE teflow_core benchmark::benchmark)
teflow_set_warnings(bench_data)
teflow_use_torch_pch(bench_data)
