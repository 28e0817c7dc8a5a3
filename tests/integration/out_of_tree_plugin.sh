#!/usr/bin/env bash
# Install the built framework into a scratch prefix, build a plugin out of tree against it with
# find_package(teflow), run the plugin's own tests, check the installed `teflow` lists it, and train
# with it added to TeFlow's objective on ablate_pool's smoke profile in one command (what a loss
# author does). Usage: out_of_tree_plugin.sh BUILD_DIR PLUGIN_SOURCE_DIR EXPERIMENTS_DIR
set -euo pipefail
build_dir=$1
plugin_src=$2
experiments=$3
name=$(basename "$plugin_src")
work=$(mktemp -d "${TMPDIR:-/tmp}/teflow-oot.XXXXXX")
trap 'rm -rf "$work"' EXIT

cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
# The installation ships the in-tree plugin too; remove it so the out-of-tree build is the only
# supervisor/$name on the path (two would be a duplicate-key error, as they should be).
rm -f "$work"/prefix/lib*/teflow/plugins/libteflow_supervisor_"$name".so
cmake -S "$plugin_src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
(cd "$work/build" && ctest --output-on-failure)
listing=$("$work/prefix/bin/teflow" plugins --plugin-dir "$work/build/plugins")
echo "$listing"
grep -q "$work/build/plugins/libteflow_supervisor_$name.so" <<<"$listing" || {
  echo "the installed teflow did not find the out-of-tree plugin" >&2; exit 1; }
# TeFlow + the out-of-tree term, one command; the term is logged beside TeFlow's.
(cd "$work" && TEFLOW_PLUGIN_PATH="$work/build/plugins" "$work/prefix/bin/teflow-run" "$experiments/ablate_pool.yaml" \
   --profile smoke --only both --add-supervisor "{name: $name, weight: 0.1}" > "$work/run.log" 2>&1) || {
  cat "$work/run.log"; exit 1; }
header=$(head -1 "$work/runs/ablate_pool/both/metrics.csv")
echo "metrics.csv: $header"
grep -q "teflow.chamfer" <<<"$header" && grep -q "$name.$name" <<<"$header" || {
  echo "the composed objective's terms are not in metrics.csv" >&2; exit 1; }
grep -q "Paper numbers not shown for both" "$work/runs/ablate_pool/report.md" || {
  echo "the report shows paper numbers for a changed objective" >&2; exit 1; }
echo "out-of-tree plugin: OK"
