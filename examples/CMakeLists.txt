# The worked examples of docs/writing-a-plugin.md, built and tested with the tests so that the
# guide's code always compiles and does what it says. Their libraries go to build/examples/plugins,
# apart from the shipped plugins: `teflow plugins` lists them only with --plugin-dir.
set(TEFLOW_EXAMPLE_PLUGIN_DIR ${PROJECT_BINARY_DIR}/examples/plugins)
foreach(_example mean_epe nearest_flow point_mlp)
  add_subdirectory(${_example})
endforeach()
