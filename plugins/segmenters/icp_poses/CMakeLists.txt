cmake_minimum_required(VERSION 3.22)
if(NOT TARGET teflow_core)
  project(teflow_icp_poses LANGUAGES CXX)
  find_package(teflow REQUIRED)
  enable_testing()
endif()
find_package(Ceres REQUIRED)
teflow_add_plugin(NAME icp_poses KIND segmenter SOURCES icp_poses.cpp point_to_plane_icp.cpp TEST test_icp_poses.cpp
                  LIBS Ceres::ceres)
