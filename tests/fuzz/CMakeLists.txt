# libFuzzer targets for the readers of files users download (issue: fuzzed readers). A project of
# its own, configured with clang (libFuzzer, AddressSanitizer, UndefinedBehaviorSanitizer): the
# framework sources each target needs are compiled into it with the sanitizers, so the fuzzer sees
# their coverage; LibTorch, HDF5 and yaml-cpp are linked as they are. Built and run by run.sh.
cmake_minimum_required(VERSION 3.22)
project(teflow_fuzz LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (CXX=clang++): libFuzzer is clang's")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)
find_path(FUZZ_HDF5_INCLUDE hdf5.h PATH_SUFFIXES hdf5/serial REQUIRED)
find_library(FUZZ_HDF5_LIBRARY NAMES hdf5_serial hdf5 PATH_SUFFIXES hdf5/serial REQUIRED)

set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(SRC ${ROOT}/framework/src)
# The framework's generated headers, for a static build: no symbol visibility, the version.
# (Written through configure_file, which touches them only when their text changes.)
file(WRITE ${CMAKE_BINARY_DIR}/export.hpp.in "#pragma once\n#define TEFLOW_API\n#define TEFLOW_NO_EXPORT\n")
file(WRITE ${CMAKE_BINARY_DIR}/version.hpp.in
     "#pragma once\n#define TEFLOW_VERSION_STRING \"fuzz\"\n#define TEFLOW_TORCH_VERSION_MAJOR 1\n#define TEFLOW_TORCH_VERSION_MINOR 13\n")
configure_file(${CMAKE_BINARY_DIR}/export.hpp.in ${CMAKE_BINARY_DIR}/generated/teflow/core/export.hpp COPYONLY)
configure_file(${CMAKE_BINARY_DIR}/version.hpp.in ${CMAKE_BINARY_DIR}/generated/teflow/core/version.hpp COPYONLY)

set(SANITIZE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
function(teflow_fuzz_target name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${ROOT}/framework/include ${CMAKE_BINARY_DIR}/generated)
  target_include_directories(${name} SYSTEM PRIVATE ${FUZZ_HDF5_INCLUDE})
  target_compile_options(${name} PRIVATE ${SANITIZE} -D_GLIBCXX_USE_CXX11_ABI=1)
  target_link_options(${name} PRIVATE ${SANITIZE})
  target_link_libraries(${name} PRIVATE torch yaml-cpp ${FUZZ_HDF5_LIBRARY})
endfunction()

teflow_fuzz_target(fuzz_index_pickle ${SRC}/data/index_files.cpp ${SRC}/data/h5_scene.cpp ${SRC}/data/scene.cpp
                   ${SRC}/data/label_keys.cpp ${SRC}/core/error.cpp ${SRC}/core/files.cpp
                   ${SRC}/core/number_text.cpp)
teflow_fuzz_target(fuzz_yaml_config ${SRC}/core/config_loader.cpp ${SRC}/core/config.cpp ${SRC}/core/suggest.cpp
                   ${SRC}/core/error.cpp)
teflow_fuzz_target(fuzz_kitti ${SRC}/data/kitti.cpp ${SRC}/data/scene.cpp ${SRC}/geometry/rigid.cpp ${SRC}/core/error.cpp)
teflow_fuzz_target(fuzz_h5_scene ${SRC}/data/h5_scene.cpp ${SRC}/data/scene.cpp ${SRC}/data/label_keys.cpp
                   ${SRC}/core/error.cpp ${SRC}/core/files.cpp ${SRC}/core/number_text.cpp)
