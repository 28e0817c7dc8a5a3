cmake_minimum_required(VERSION 3.22)
if(NOT TARGET teflow_core)  # built on its own against an installed teflow
  project(point_mlp LANGUAGES CXX)
  find_package(teflow REQUIRED)
  enable_testing()
endif()
teflow_add_plugin(NAME point_mlp KIND backbone SOURCES point_mlp.cpp TEST test_point_mlp.cpp
                  OUTPUT_DIR ${TEFLOW_EXAMPLE_PLUGIN_DIR})
