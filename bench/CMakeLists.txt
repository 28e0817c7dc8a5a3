# Google Benchmark programs (libbenchmark-dev). Results and commands go to bench/RESULTS.md.
find_package(benchmark REQUIRED)
foreach(bench bench_data bench_geometry bench_cluster bench_losses bench_sparse_conv)
  add_executable(${bench} ${bench}.cpp)
  target_link_libraries(${bench} PRIVATE teflow_core benchmark::benchmark)
  teflow_set_warnings(${bench})
  teflow_use_torch_pch(${bench})
  target_compile_definitions(${bench} PRIVATE TEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # kitti_sequence.hpp
endforeach()

# Quality and parity tools (plain programs): HDBSCAN against reference labels computed outside
# the project; DUFOMap's SA/DA on synthetic scenes; the accuracy of SeFlow/TeFlow targets; backbone
# time and memory per window; the solvers' time per iteration and per pair; what each kind of
# prediction error costs in the metric.
foreach(tool hdbscan_parity dufomap_quality supervision_targets backbone_speed solver_speed metric_sensitivity
    allreduce_speed)
  add_executable(${tool} ${tool}.cpp)
  target_link_libraries(${tool} PRIVATE teflow_core)
  teflow_set_warnings(${tool})
  teflow_use_torch_pch(${tool})
endforeach()
