# teflow_add_plugin(): the one way to build a teflow plugin, in tree or out of tree.
#
#   teflow_add_plugin(
#     NAME    flow_magnitude           # registry name (snake_case); key is <kind>/<name>
#     KIND    supervisor               # backbone | supervisor | segmenter | metric | solver
#     SOURCES flow_magnitude.cpp ...   # the registering .cpp plus private sources
#     [TEST   test_flow_magnitude.cpp] # GoogleTest file; gets TEFLOW_PLUGIN_FILE defined
#     [TEST_SOURCES internal.cpp ...]   # private sources the test compiles in, to test them directly
#     [LIBS   extra link targets]
#     [OUTPUT_DIR dir])                # default: the build's plugin folder
#
# The plugin is a MODULE library named teflow_<kind>_<name>, with hidden visibility (inlines too),
# linked with --no-undefined so a missing symbol is a link error rather than a load error, and with
# warnings as errors on the plugin's own code only (LibTorch headers are SYSTEM).
include_guard(GLOBAL)
include(GoogleTest OPTIONAL)

set(TEFLOW_KNOWN_KINDS backbone supervisor segmenter metric solver)

# Warnings for teflow's own code: strict, and errors. Third-party headers are SYSTEM.
function(teflow_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror>)
endfunction()

# Reuse the precompiled LibTorch headers of the teflow build when there is one; otherwise (out of
# tree) precompile them for this target alone.
function(teflow_use_torch_pch target)
  # GCC accepts a PCH only with the same PIC/PIE setting: executables get -fPIE from CMake, so
  # compile them -fPIC like the libraries (still linked as position-independent executables).
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "EXECUTABLE")
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
  if(TARGET teflow_torch_pch)
    target_precompile_headers(${target} REUSE_FROM teflow_torch_pch)
  elseif(NOT DEFINED TEFLOW_USE_PCH OR TEFLOW_USE_PCH)
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
  endif()
endfunction()

function(teflow_add_plugin)
  cmake_parse_arguments(ARG "" "NAME;KIND;TEST;OUTPUT_DIR" "SOURCES;LIBS;TEST_SOURCES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_KIND OR NOT ARG_SOURCES)
    message(FATAL_ERROR "teflow_add_plugin: NAME, KIND and SOURCES are required")
  endif()
  if(NOT ARG_KIND IN_LIST TEFLOW_KNOWN_KINDS)
    message(FATAL_ERROR "teflow_add_plugin(${ARG_NAME}): KIND '${ARG_KIND}' is not one of: "
                        "${TEFLOW_KNOWN_KINDS}")
  endif()
  if(NOT ARG_NAME MATCHES "^[a-z][a-z0-9_]*$")
    message(FATAL_ERROR "teflow_add_plugin: NAME '${ARG_NAME}' must be snake_case ([a-z][a-z0-9_]*)")
  endif()
  set(target teflow_${ARG_KIND}_${ARG_NAME})
  if(NOT ARG_OUTPUT_DIR)
    if(DEFINED TEFLOW_PLUGIN_OUTPUT_DIR)
      set(ARG_OUTPUT_DIR ${TEFLOW_PLUGIN_OUTPUT_DIR})
    else()
      set(ARG_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
    endif()
  endif()

  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET teflow_core)
    target_link_libraries(${target} PRIVATE teflow_core ${ARG_LIBS})
  else()
    target_link_libraries(${target} PRIVATE teflow::core ${ARG_LIBS})
  endif()
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${target}
    LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    CXX_STANDARD 17
    CXX_STANDARD_REQUIRED ON
    POSITION_INDEPENDENT_CODE ON)
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  # Every plugin of this build, for the `teflow_programs` target (what an experiment run needs).
  set_property(GLOBAL APPEND PROPERTY TEFLOW_PLUGIN_TARGETS ${target})
  teflow_set_warnings(${target})
  teflow_use_torch_pch(${target})
  if(DEFINED TEFLOW_PLUGIN_INSTALL_DIR)
    install(TARGETS ${target} LIBRARY DESTINATION ${TEFLOW_PLUGIN_INSTALL_DIR})
  endif()

  if(ARG_TEST AND (NOT DEFINED TEFLOW_BUILD_TESTS OR TEFLOW_BUILD_TESTS))
    if(NOT TARGET GTest::gtest_main)
      find_package(GTest REQUIRED)
    endif()
    set(test_target test_${ARG_KIND}_${ARG_NAME})
    add_executable(${test_target} ${ARG_TEST} ${ARG_TEST_SOURCES})
    if(TARGET teflow_core)
      target_link_libraries(${test_target} PRIVATE teflow_core GTest::gtest_main)
    else()
      target_link_libraries(${test_target} PRIVATE teflow::core GTest::gtest_main)
    endif()
    target_compile_definitions(${test_target} PRIVATE
      TEFLOW_PLUGIN_FILE="$<TARGET_FILE:${target}>")
    add_dependencies(${test_target} ${target})
    teflow_set_warnings(${test_target})
    teflow_use_torch_pch(${test_target})
    gtest_discover_tests(${test_target} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${ARG_KIND}/${ARG_NAME}.")
  endif()
endfunction()
