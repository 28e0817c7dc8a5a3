cmake_minimum_required(VERSION 3.22)
if(NOT TARGET teflow_core)  # built on its own against an installed teflow
  project(mean_epe LANGUAGES CXX)
  find_package(teflow REQUIRED)
  enable_testing()
endif()
teflow_add_plugin(NAME mean_epe KIND metric SOURCES mean_epe.cpp TEST test_mean_epe.cpp
                  OUTPUT_DIR ${TEFLOW_EXAMPLE_PLUGIN_DIR})
