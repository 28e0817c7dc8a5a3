# teflow_core: the one shared library every app and plugin links (registry, loader, config, API).

# Precompiled LibTorch headers, built once and reused by every target that includes LibTorch.
if(TEFLOW_USE_PCH)
  add_library(teflow_torch_pch OBJECT src/pch/torch_pch.cpp)
  target_link_libraries(teflow_torch_pch PRIVATE torch OpenMP::OpenMP_CXX)
  target_precompile_headers(teflow_torch_pch PRIVATE <torch/torch.h>)
  teflow_set_warnings(teflow_torch_pch)  # same flags as its users, or GCC rejects the PCH
endif()

# HDF5 (libhdf5-dev), the serial build: Debian installs serial and MPI variants side by side.
# Private to teflow_core (plugins never see it), found directly so no C language is needed.
find_path(TEFLOW_HDF5_INCLUDE hdf5.h PATH_SUFFIXES hdf5/serial REQUIRED)
find_library(TEFLOW_HDF5_LIBRARY NAMES hdf5_serial hdf5 PATH_SUFFIXES hdf5/serial REQUIRED)
find_package(PNG REQUIRED)
# FLANN (libflann-dev) has no CMake package and its pkg-config file drags in an -lhdf5 the linker
# cannot find: use the headers and link the library by name, with lz4 (its serialisation).
find_path(TEFLOW_FLANN_INCLUDE flann/flann.hpp REQUIRED)
find_library(TEFLOW_LZ4_LIBRARY NAMES lz4 REQUIRED)  # libpng-dev, for the bird's-eye images

# Gloo's headers (libgloo-dev): LibTorch's c10d headers include them (data-parallel training);
# libtorch-dev does not depend on the package.
find_path(TEFLOW_GLOO_INCLUDE gloo/config.h)
if(NOT TEFLOW_GLOO_INCLUDE)
  message(FATAL_ERROR "gloo/config.h not found: install libgloo-dev (./setup.sh does), which "
                      "LibTorch's c10d headers need for data-parallel training")
endif()

set(TEFLOW_GENERATED_INCLUDE ${PROJECT_BINARY_DIR}/generated/include)
configure_file(include/teflow/core/version.hpp.in ${TEFLOW_GENERATED_INCLUDE}/teflow/core/version.hpp @ONLY)

# The fused sparse-convolution kernels: one translation unit per instruction set, each with its
# own target flags and no LibTorch header (so no precompiled header); the build stays portable and
# teflow/nn/kernel_isa.hpp picks the variant at run time.
add_library(teflow_fused_kernels OBJECT
  src/nn/kernels/fused_conv_generic.cpp
  src/nn/kernels/fused_conv_avx2.cpp
  src/nn/kernels/fused_conv_avx512.cpp)
set_target_properties(teflow_fused_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)
teflow_set_warnings(teflow_fused_kernels)
set_source_files_properties(src/nn/kernels/fused_conv_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
set_source_files_properties(src/nn/kernels/fused_conv_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512vl;-mavx2;-mfma;-ffp-contract=fast")

add_library(teflow_core SHARED
  $<TARGET_OBJECTS:teflow_fused_kernels>
  src/core/error.cpp
  src/core/files.cpp
  src/core/stop_signal.cpp
  src/core/number_text.cpp
  src/core/static_file_server.cpp
  src/core/suggest.cpp
  src/core/config.cpp
  src/core/config_loader.cpp
  src/core/options.cpp
  src/core/registry.cpp
  src/core/plugin_loader.cpp
  src/core/log.cpp
  src/core/progress.cpp
  src/core/process_environment.cpp
  src/core/blas_threads.cpp
  src/core/random_engine.cpp
  src/core/normal_noise.cpp
  src/api/supervisor.cpp
  src/api/metric.cpp
  src/api/segmenter.cpp
  src/api/backbone.cpp
  src/api/extra_outputs.cpp
  src/api/solver.cpp
  src/api/window_needs.cpp
  src/data/scene.cpp
  src/data/categories.cpp
  src/data/kitti.cpp
  src/data/h5_scene.cpp
  src/data/index_files.cpp
  src/data/label_keys.cpp
  src/data/synth/synth_presets.cpp
  src/data/synth/synth_layout.cpp
  src/data/synth/synth_structures.cpp
  src/data/synth/synth_raycast.cpp
  src/data/synth/synth_generate.cpp
  src/data/data_stats.cpp
  src/viz/image.cpp
  src/viz/flow_colors.cpp
  src/viz/bev.cpp
  src/viz/bev_labels.cpp
  src/viz/line_plot.cpp
  src/viz/loss_curve.cpp
  src/data/window_builder.cpp
  src/data/labelled_scene.cpp
  src/data/scene_labels.cpp
  src/train/augment.cpp
  src/train/objective.cpp
  src/train/step_profile.cpp
  src/train/train_options.cpp
  src/train/model_file.cpp
  src/dist/launch_environment.cpp
  src/dist/process_group.cpp
  src/dist/gradient_averager.cpp
  src/dist/shard.cpp
  src/dist/local_launcher.cpp
  src/train/trainer.cpp
  src/train/window_cache.cpp
  src/run/tool_defaults.cpp
  src/train/checkpoint.cpp
  src/train/lr_schedule.cpp
  src/train/optimizer_factory.cpp
  src/train/fused_adam.cpp
  src/train/observers/train_observer.cpp
  src/train/observers/metrics_log.cpp
  src/train/observers/validator.cpp
  src/train/observers/checkpointer.cpp
  src/train/observers/loss_curve_drawer.cpp
  src/train/observers/progress_reporter.cpp
  src/eval/evaluate_backbone.cpp
  src/eval/evaluate_flow.cpp
  src/eval/eval_round.cpp
  src/eval/prediction_writer.cpp
  src/eval/evaluate_solver.cpp
  src/solvers/neural_prior.cpp
  src/run/report.cpp
  src/geometry/rigid.cpp
  src/geometry/knn.cpp
  src/geometry/ball_query.cpp
  src/geometry/device_nearest.cpp
  src/eval/evaluator.cpp
  src/eval/eval_report.cpp
  src/eval/stored_predictions.cpp
  src/eval/target_quality.cpp
  src/geometry/compact_kdtree.cpp
  src/geometry/morton_order.cpp
  src/geometry/chamfer.cpp
  src/geometry/voxel.cpp
  src/geometry/distance_transform.cpp
  src/nn/rulebook.cpp
  src/nn/sparse_tensor.cpp
  src/nn/sparse_conv.cpp
  src/nn/fused_conv.cpp
  src/nn/kernels/kernel_isa.cpp
  src/nn/sparse_batch_norm.cpp
  src/nn/batch_norm_relu.cpp
  src/nn/sync_batch_norm.cpp
  src/nn/voxel_grid.cpp
  src/nn/pillar_feature_net.cpp
  src/nn/point_head.cpp
  src/nn/pillar_unet.cpp
  src/nn/dense_pillars.cpp
  src/nn/point_gru_decoder.cpp
  src/nn/pillar_voting.cpp
  src/nn/conv_profile.cpp
  src/cluster/mutual_reachability_mst.cpp
  src/cluster/hdbscan.cpp
  src/cluster/agreement.cpp
  src/losses/temporal_ensembling.cpp
  src/losses/window_labels.cpp
  src/losses/moved_cluster_target.cpp
  src/losses/seflow_terms.cpp
  src/losses/instance_mask_terms.cpp
  src/run/experiment.cpp
  src/run/model_sizes.cpp
  src/run/targets_stage.cpp
  src/run/plan_printer.cpp
  src/run/plugin_resolution.cpp
  src/run/runner.cpp
  src/run/seed_summary.cpp
  src/run/session.cpp
  src/run/data_stage.cpp
  src/run/label_export.cpp
  src/run/objective_parts.cpp
  src/run/label_stage.cpp
  src/run/supervise.cpp
  src/run/predict.cpp
  src/run/view_export.cpp)
add_library(teflow::core ALIAS teflow_core)
set_target_properties(teflow_core PROPERTIES
  EXPORT_NAME core
  OUTPUT_NAME teflow_core
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

include(GenerateExportHeader)
generate_export_header(teflow_core
  BASE_NAME TEFLOW
  EXPORT_MACRO_NAME TEFLOW_API
  EXPORT_FILE_NAME ${TEFLOW_GENERATED_INCLUDE}/teflow/core/export.hpp)

target_include_directories(teflow_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${TEFLOW_GENERATED_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(teflow_core
  PUBLIC torch Boost::headers OpenMP::OpenMP_CXX  # OpenMP: see cmake/TeflowDependencies.cmake
  PRIVATE yaml-cpp Boost::filesystem ${TEFLOW_HDF5_LIBRARY} PNG::PNG ${TEFLOW_LZ4_LIBRARY} ${CMAKE_DL_LIBS} Threads::Threads)
target_include_directories(teflow_core SYSTEM PRIVATE ${TEFLOW_HDF5_INCLUDE} ${TEFLOW_FLANN_INCLUDE})
target_compile_features(teflow_core PUBLIC cxx_std_17)
teflow_set_warnings(teflow_core)
teflow_use_torch_pch(teflow_core)
# The source tree's experiments: where a build that is not installed finds base/tool_defaults.yaml.
# The standard library's normal draws, bit for bit: no fused multiply-adds (normal_noise.hpp), so
# its own flags and no precompiled header (GCC refuses a PCH built with other flags).
set_source_files_properties(src/core/normal_noise.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off" SKIP_PRECOMPILE_HEADERS ON)
set_source_files_properties(src/run/tool_defaults.cpp PROPERTIES
  COMPILE_DEFINITIONS "TEFLOW_SOURCE_EXPERIMENTS_DIR=\"${PROJECT_SOURCE_DIR}/experiments\"")
# The source tree's viewer/ (the page and, after setup.sh's `npm ci`, three.js) for `teflow view`.
set_source_files_properties(src/run/view_export.cpp PROPERTIES
  COMPILE_DEFINITIONS "TEFLOW_SOURCE_VIEWER_DIR=\"${PROJECT_SOURCE_DIR}/viewer\"")

# ---- apps
find_path(TEFLOW_CLI11_INCLUDE CLI/CLI.hpp REQUIRED)  # libcli11-dev (header-only)
foreach(app teflow_run teflow_main)
  add_executable(${app} apps/${app}.cpp)
  target_link_libraries(${app} PRIVATE teflow_core)
  target_include_directories(${app} SYSTEM PRIVATE ${TEFLOW_CLI11_INCLUDE})
  teflow_set_warnings(${app})
  teflow_use_torch_pch(${app})
endforeach()
# `teflow`: one file per subcommand (apps/commands/<name>_command.cpp, each listed in
# apps/commands/command_table.hpp), main only dispatches
file(GLOB _teflow_command_sources CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/apps/commands/*_command.cpp)
target_sources(teflow_main PRIVATE apps/commands/command.cpp ${_teflow_command_sources})
target_include_directories(teflow_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/apps)
set_target_properties(teflow_run PROPERTIES OUTPUT_NAME teflow-run)
set_target_properties(teflow_main PROPERTIES OUTPUT_NAME teflow)

install(TARGETS teflow_core teflow_run teflow_main EXPORT teflowTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/teflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
# The experiments, with base/tool_defaults.yaml (teflow/run/tool_defaults.hpp finds it there).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/experiments DESTINATION ${CMAKE_INSTALL_DATADIR}/teflow)
install(DIRECTORY ${TEFLOW_GENERATED_INCLUDE}/teflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
