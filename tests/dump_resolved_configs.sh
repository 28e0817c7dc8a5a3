#!/bin/bash
# dump_resolved_configs.sh BIN_DIR OUT_DIR — every shipped experiment's resolved configuration,
# one file per experiment × profile × variant (OUT_DIR/<experiment>.<profile>.<variant>.yaml, as
# `teflow config` prints it and a run's config.yaml holds it). Run it before and after a change to
# the experiments, the profiles or a plugin's sizes, then `diff -r BEFORE AFTER`: what differs is
# what the change did to every row (docs/experiments.md, "Model sizes moved into the plugins").
set -euo pipefail
bin=${1:?usage: dump_resolved_configs.sh BIN_DIR OUT_DIR}
out=${2:?usage: dump_resolved_configs.sh BIN_DIR OUT_DIR}
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/.."   # relative experiment paths: the files name no checkout folder
count=0
for file in experiments/*.yaml; do
  stem=$(basename "$file" .yaml)
  plan=$("$bin/teflow-run" "$file" --dry-run)   # profiles and variants (the same on every profile)
  profiles=$(sed -n 's/.*(profiles: \(.*\))$/\1/p' <<< "$plan" | tr -d ',')
  variants=$(sed -n 's/^  variants [0-9]*: \(.*\)$/\1/p' <<< "$plan" | tr -d ',')
  for profile in $profiles; do
    for variant in $variants; do
      "$bin/teflow" config "$file" --profile "$profile" --variant "$variant" \
        > "$out/$stem.$profile.$variant.yaml"
      count=$((count + 1))
    done
  done
done
echo "dump_resolved_configs: $count configurations in $out"
