cmake_minimum_required(VERSION 3.22)
if(NOT TARGET teflow_core)
  project(teflow_deltaflow LANGUAGES CXX)
  find_package(teflow REQUIRED)
  enable_testing()
endif()
teflow_add_plugin(NAME deltaflow KIND backbone SOURCES deltaflow.cpp minkunet.cpp delta_scheme.cpp
  TEST test_deltaflow.cpp TEST_SOURCES delta_scheme.cpp)
