# One folder per plugin; each has a CMakeLists.txt with a single teflow_add_plugin() call.
file(GLOB _teflow_plugin_lists RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} */*/CMakeLists.txt)
list(SORT _teflow_plugin_lists)
foreach(_list ${_teflow_plugin_lists})
  get_filename_component(_dir ${_list} DIRECTORY)
  add_subdirectory(${_dir})
endforeach()
