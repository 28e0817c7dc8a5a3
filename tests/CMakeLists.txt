find_package(GTest REQUIRED)
include(GoogleTest)

# ---- small plugin libraries for the loader tests (never installed, never in the plugin folder)
set(TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/test_plugins)
function(teflow_test_plugin name source folder)
  cmake_parse_arguments(ARG "ALLOW_UNDEFINED;TORCH" "" "DEFINES" ${ARGN})
  add_library(${name} MODULE framework/plugins/${source})
  target_link_libraries(${name} PRIVATE teflow_core)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  set_target_properties(${name} PROPERTIES
    OUTPUT_NAME teflow_${name}
    LIBRARY_OUTPUT_DIRECTORY ${TEST_PLUGIN_DIR}/${folder})
  if(NOT ARG_ALLOW_UNDEFINED)
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  teflow_set_warnings(${name})
  if(ARG_TORCH)
    teflow_use_torch_pch(${name})
  endif()
  list(APPEND TEFLOW_TEST_PLUGINS ${name})
  set(TEFLOW_TEST_PLUGINS ${TEFLOW_TEST_PLUGINS} PARENT_SCOPE)
endfunction()

teflow_test_plugin(good good_plugin.cpp good TORCH)
teflow_test_plugin(good_again good_plugin.cpp duplicate TORCH)
teflow_test_plugin(abi_version descriptor_mismatch.cpp abi DEFINES MISMATCH_ABI_VERSION)
teflow_test_plugin(torch_version descriptor_mismatch.cpp torch DEFINES MISMATCH_TORCH)
teflow_test_plugin(cxx_abi descriptor_mismatch.cpp cxx DEFINES MISMATCH_CXX11_ABI)
teflow_test_plugin(no_descriptor no_descriptor.cpp nodesc)
teflow_test_plugin(undefined_symbol undefined_symbol.cpp undefined ALLOW_UNDEFINED)
teflow_test_plugin(wrong_registration wrong_registration.cpp wrongreg TORCH)

# ---- test programs
function(teflow_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE teflow_core GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TEFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TEFLOW_TEST_PLUGIN_DIR="${TEST_PLUGIN_DIR}"
    TEFLOW_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/framework/fixtures"
    TEFLOW_RUN_BINARY="$<TARGET_FILE:teflow_run>"
    TEFLOW_TOOL_BINARY="$<TARGET_FILE:teflow_main>")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # kitti_sequence.hpp
  teflow_set_warnings(${name})
  teflow_use_torch_pch(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

teflow_test(test_framework SOURCES
  framework/test_suggest.cpp
  framework/test_config.cpp
  framework/test_options.cpp
  framework/test_experiment.cpp
  framework/test_model_sizes.cpp
  framework/test_progress.cpp
  framework/test_report.cpp
  framework/test_ground_truth_access.cpp
  framework/test_seed_summary.cpp
  framework/test_safe_writes.cpp
  framework/test_parallel_loops.cpp
  framework/test_random_draws.cpp
  framework/test_process_environment.cpp
  framework/test_tool_defaults.cpp
  viz/test_bev.cpp
  framework/test_static_file_server.cpp
  viz/test_plots.cpp
  train/test_schedule.cpp
  train/test_augment.cpp
  train/test_objective.cpp
  train/test_fused_adam.cpp
  train/test_step_profile.cpp
  train/test_model_file.cpp
  train/test_train_loop.cpp
  train/test_extra_outputs.cpp)
teflow_test(test_data SOURCES
  data/test_window_builder.cpp
  data/test_kitti.cpp
  data/test_h5_scene.cpp
  data/test_synth.cpp
  data/test_data_stats.cpp
  data/test_data_stage.cpp
  data/test_index_files.cpp
  data/test_label_stage.cpp
  data/test_label_export.cpp)
add_dependencies(test_data teflow_segmenter_dufomap teflow_segmenter_hdbscan)
target_include_directories(test_data SYSTEM PRIVATE ${TEFLOW_HDF5_INCLUDE})
target_link_libraries(test_data PRIVATE ${TEFLOW_HDF5_LIBRARY})
teflow_test(test_geometry SOURCES geometry/test_knn_chamfer.cpp geometry/test_device_nearest.cpp geometry/test_voxel.cpp geometry/test_distance_transform.cpp geometry/test_ball_query.cpp)
teflow_test(test_nn SOURCES nn/test_sparse_conv.cpp nn/test_fused_conv.cpp nn/test_batch_norm_relu.cpp nn/test_encoders.cpp nn/test_pillar_unet.cpp nn/test_pillar_voting.cpp)
teflow_test(test_cluster SOURCES cluster/test_hdbscan.cpp)
teflow_test(test_losses SOURCES losses/test_temporal_ensembling.cpp losses/test_instance_mask_terms.cpp)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # the independent Kabsch of test_instance_mask_terms
target_link_libraries(test_losses PRIVATE Eigen3::Eigen)
teflow_test(test_eval SOURCES eval/test_evaluator.cpp eval/test_evaluate_backbone.cpp eval/test_evaluate_solver.cpp
  eval/test_target_quality.cpp)
add_dependencies(test_eval teflow_metric_threeway_epe teflow_metric_bucketed_epe teflow_metric_range_epe)
teflow_test(test_rungs SOURCES train/test_supervised_ceiling.cpp)
add_dependencies(test_rungs teflow_backbone_deltaflow teflow_supervisor_deflow)
# Data-parallel training: the test starts real ranks of dist_train_worker on loopback.
add_executable(dist_train_worker dist/dist_train_worker.cpp)
target_link_libraries(dist_train_worker PRIVATE teflow_core)
teflow_set_warnings(dist_train_worker)
teflow_use_torch_pch(dist_train_worker)
teflow_test(test_dist SOURCES dist/test_distributed.cpp)
target_compile_definitions(test_dist PRIVATE TEFLOW_DIST_WORKER="$<TARGET_FILE:dist_train_worker>")
add_dependencies(test_dist dist_train_worker teflow_main)
teflow_test(test_plugin_loader SOURCES framework/test_plugin_loader.cpp)
add_dependencies(test_plugin_loader ${TEFLOW_TEST_PLUGINS})
teflow_test(test_cli SOURCES integration/test_cli.cpp)
add_dependencies(test_cli teflow_run teflow_main teflow_backbone_deltaflow teflow_supervisor_flow_magnitude teflow_supervisor_teflow
  teflow_supervisor_seflow teflow_supervisor_seflowpp teflow_metric_threeway_epe
  teflow_metric_bucketed_epe teflow_metric_range_epe teflow_segmenter_dufomap teflow_segmenter_hdbscan
  teflow_segmenter_ground_truth teflow_supervisor_deflow teflow_supervisor_smoothness
  teflow_backbone_deflow teflow_backbone_semanticflow teflow_supervisor_semanticflow)

# ---- every shipped experiment end to end under the smoke profile (labels, training, evaluation,
# report), each in its own output and cache folder so they can run in parallel
file(GLOB _teflow_experiments RELATIVE ${PROJECT_SOURCE_DIR}/experiments ${PROJECT_SOURCE_DIR}/experiments/*.yaml)
foreach(_file ${_teflow_experiments})
  get_filename_component(_name ${_file} NAME_WE)
  set(_dir ${PROJECT_BINARY_DIR}/experiment_smoke/${_name})
  add_test(NAME experiment.${_name}.smoke
    COMMAND $<TARGET_FILE:teflow_run> ${PROJECT_SOURCE_DIR}/experiments/${_file} --profile smoke
            --set runtime.output_dir=${_dir}/runs --set data.cache_dir=${_dir}/cache)
  set_tests_properties(experiment.${_name}.smoke PROPERTIES TIMEOUT 600 LABELS experiment
    PASS_REGULAR_EXPRESSION "Report: .*/report.md"
    FAIL_REGULAR_EXPRESSION "variant\\(s\\) failed")
endforeach()
# With only the dynamic cluster loss on and no dynamic point in the smoke scenes, the steps have
# no gradient: counted and reported, not a crash.
set_tests_properties(experiment.ablate_loss.smoke PROPERTIES
  PASS_REGULAR_EXPRESSION "dcls: 4 steps in .* 4 steps without gradient")

# ---- the browser viewer in a real browser (Debian's chromium headless, WebGL through SwiftShader,
# playwright-core from viewer/node_modules; setup.sh installs both): `teflow view` on a trained
# smoke run, served on the loopback (viewer/test/browser_test.mjs lists its checks)
add_executable(flow_color_table viz/flow_color_table.cpp)
target_link_libraries(flow_color_table PRIVATE teflow_core)
teflow_set_warnings(flow_color_table)
find_program(TEFLOW_NODE node)
add_test(NAME viewer.browser
  COMMAND ${TEFLOW_NODE} ${PROJECT_SOURCE_DIR}/viewer/test/browser_test.mjs
          --bin $<TARGET_FILE_DIR:teflow_main> --flow-table $<TARGET_FILE:flow_color_table>
          --work ${PROJECT_BINARY_DIR}/viewer-test
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(viewer.browser PROPERTIES TIMEOUT 300 LABELS viewer
  PASS_REGULAR_EXPRESSION "all checks passed")
add_dependencies(test_cli flow_color_table)

# ---- the front pages' links (files and heading anchors) and commands (their --help / --dry-run
# forms) work
add_test(NAME docs.links_and_commands_work
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.sh $<TARGET_FILE_DIR:teflow_main>
          README.md docs/README.md docs/results.md docs/viewer.md docs/commands.md
          docs/writing-a-plugin.md docs/experiments.md docs/experiments-history.md
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME docs.a_broken_link_or_command_is_refused
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.sh $<TARGET_FILE_DIR:teflow_main>
          tests/framework/fixtures/broken_links.md
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.a_broken_link_or_command_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "4 failure\\(s\\)")

# ---- the example plugin built out of tree against an installed teflow (what a user does)
add_test(NAME install.out_of_tree_plugin
  COMMAND ${CMAKE_COMMAND} -E env bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/out_of_tree_plugin.sh
          ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/plugins/supervisors/smoothness ${PROJECT_SOURCE_DIR}/experiments)
set_tests_properties(install.out_of_tree_plugin PROPERTIES TIMEOUT 900 LABELS install)

# ---- the framework's includes point down its layers and the plugins' stay within theirs
# (framework/layers.txt), and the check itself refuses an upward include (a fixture whose core
# header includes run/) and a plugin that includes run/
add_test(NAME layers.framework_includes_point_down
  COMMAND bash ${PROJECT_SOURCE_DIR}/framework/check_layers.sh ${PROJECT_SOURCE_DIR}/framework)
add_test(NAME layers.an_upward_include_is_refused
  COMMAND bash ${PROJECT_SOURCE_DIR}/framework/check_layers.sh ${CMAKE_CURRENT_SOURCE_DIR}/framework/layers_fixture)
set_tests_properties(layers.an_upward_include_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "core/upward_include.hpp:2: layer core includes teflow/run/"
  FAIL_REGULAR_EXPRESSION "downward_include;every include points down")
add_test(NAME layers.a_plugin_that_includes_run_is_refused
  COMMAND bash ${PROJECT_SOURCE_DIR}/framework/check_layers.sh ${CMAKE_CURRENT_SOURCE_DIR}/framework/layers_fixture
          ${CMAKE_CURRENT_SOURCE_DIR}/framework/layers_fixture/plugins)
set_tests_properties(layers.a_plugin_that_includes_run_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "reads_the_runner.cpp:3: plugin includes teflow/run/"
  FAIL_REGULAR_EXPRESSION "reads_the_runner.cpp:2|every include points down")
set_tests_properties(layers.framework_includes_point_down layers.an_upward_include_is_refused
  layers.a_plugin_that_includes_run_is_refused PROPERTIES LABELS layers)

# ---- every C++ file is clang-formatted (.clang-format), and the check refuses a misformatted one
add_test(NAME format.sources_are_clang_formatted COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh)
add_test(NAME format.a_misformatted_file_is_refused
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${CMAKE_CURRENT_SOURCE_DIR}/framework/format_fixture)
set_tests_properties(format.sources_are_clang_formatted PROPERTIES SKIP_RETURN_CODE 77 LABELS format)
set_tests_properties(format.a_misformatted_file_is_refused PROPERTIES LABELS format
  PASS_REGULAR_EXPRESSION "misformatted.cpp: not clang-formatted"
  FAIL_REGULAR_EXPRESSION "all clang-formatted;skipped")
