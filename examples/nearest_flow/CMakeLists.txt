cmake_minimum_required(VERSION 3.22)
if(NOT TARGET teflow_core)  # built on its own against an installed teflow
  project(nearest_flow LANGUAGES CXX)
  find_package(teflow REQUIRED)
  enable_testing()
endif()
teflow_add_plugin(NAME nearest_flow KIND solver SOURCES nearest_flow.cpp
                  TEST test_nearest_flow.cpp OUTPUT_DIR ${TEFLOW_EXAMPLE_PLUGIN_DIR})
