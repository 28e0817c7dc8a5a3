# teflow: a C++17 plugin framework for self-supervised LiDAR scene flow (TeFlow, CVPR 2026).
cmake_minimum_required(VERSION 3.22)
project(teflow VERSION 0.1.0 LANGUAGES CXX)

option(TEFLOW_BUILD_TESTS "Build the GoogleTest suite (run with ctest)" ON)
option(TEFLOW_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(TEFLOW_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TEFLOW_USE_PCH "Precompile the LibTorch headers once and reuse them" ON)

# Default the build type only when the user gave none (never override a choice).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Hidden by default everywhere (core, plugins, apps, the PCH): exported API is marked TEFLOW_API.
# One setting for all targets also keeps the precompiled header valid for every one of them.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

# One output layout for the build tree and the install tree: bin/, lib/, lib/teflow/plugins/.
# The plugin loader finds plugins relative to libteflow_core.so, so both layouts work unchanged.
include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(TEFLOW_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/teflow/plugins)
set(TEFLOW_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/teflow/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(TeflowDependencies)
include(TeflowPlugin)

if(TEFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TEFLOW_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(framework)
add_subdirectory(plugins)
# What running an experiment needs, without the tests and benchmarks: `./setup.sh --run` builds
# only this target (cmake --build build --target teflow_programs).
get_property(_teflow_plugin_targets GLOBAL PROPERTY TEFLOW_PLUGIN_TARGETS)
add_custom_target(teflow_programs)
add_dependencies(teflow_programs teflow_run teflow_main ${_teflow_plugin_targets})
if(TEFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(examples)  # docs/writing-a-plugin.md's worked examples, built and tested
endif()
if(TEFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- install: headers, core library, apps, plugins, and the CMake package for out-of-tree plugins.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/teflowConfig.cmake.in
  ${PROJECT_BINARY_DIR}/teflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teflow
  PATH_VARS TEFLOW_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/teflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/teflowConfig.cmake ${PROJECT_BINARY_DIR}/teflowConfigVersion.cmake
  cmake/TeflowPlugin.cmake cmake/TeflowDependencies.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teflow)
install(EXPORT teflowTargets NAMESPACE teflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teflow)
