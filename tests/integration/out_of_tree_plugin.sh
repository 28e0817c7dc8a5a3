#!/usr/bin/env bash
# Install the built framework into a scratch prefix, build the example plugin out of tree against
# it with find_package(teflow), run the plugin's own tests, and check the installed `teflow`
# lists it. Usage: out_of_tree_plugin.sh BUILD_DIR PLUGIN_SOURCE_DIR
set -euo pipefail
build_dir=$1
plugin_src=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/teflow-oot.XXXXXX")
trap 'rm -rf "$work"' EXIT

cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
# The installation ships the example plugin too; remove it so the out-of-tree build is the only
# supervisor/flow_magnitude on the path (two would be a duplicate-key error, as they should be).
rm -f "$work"/prefix/lib*/teflow/plugins/libteflow_supervisor_flow_magnitude.so
cmake -S "$plugin_src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
(cd "$work/build" && ctest --output-on-failure)
listing=$(TEFLOW_PLUGIN_PATH="$work/build/plugins" "$work/prefix/bin/teflow" plugins)
echo "$listing"
grep -q "$work/build/plugins/libteflow_supervisor_flow_magnitude.so" <<<"$listing" || {
  echo "the installed teflow did not find the out-of-tree plugin" >&2; exit 1; }
echo "out-of-tree plugin: OK"
