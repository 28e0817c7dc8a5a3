#!/usr/bin/env bash
# Fails when a framework file includes a layer above its own (framework/layers.txt lists the
# allowed arrows). Usage: framework/check_layers.sh [FRAMEWORK_DIR]; prints every offending include
# as file:line, the arrow and the allowed ones, and exits 1; exits 0 with a one-line summary.
set -euo pipefail
root="${1:-$(dirname "$0")}"
layers="$root/layers.txt"
[[ -f "$layers" ]] || { echo "check_layers: $layers: no such file" >&2; exit 2; }

declare -A allowed
while IFS= read -r line; do
  line="${line%%#*}"
  [[ "$line" =~ ^[[:space:]]*$ ]] && continue
  name="${line%%:*}"
  name="${name//[[:space:]]/}"
  allowed[$name]=" $name ${line#*:} "
done <"$layers"

bad=0
files=0
for base in "$root/include/teflow" "$root/src"; do
  for dir in "$base"/*/; do
    layer="$(basename "$dir")"
    [[ "$layer" == pch ]] && continue  # the precompiled-header translation unit: LibTorch only
    if [[ -z "${allowed[$layer]+set}" ]]; then
      echo "check_layers: ${dir#"$root"/} is layer '$layer', which $layers does not list (add it with the layers it may include)"
      bad=1
      continue
    fi
    while IFS= read -r file; do
      files=$((files + 1))
      while IFS=: read -r number target; do
        [[ "${allowed[$layer]}" == *" $target "* ]] && continue
        echo "${file#"$root"/}:$number: layer $layer includes teflow/$target/ (allowed:${allowed[$layer]% })"
        bad=1
      done < <(grep -n -o '^[[:space:]]*#[[:space:]]*include[[:space:]]*"teflow/[a-z_]*/' "$file" |
               sed -E 's|^([0-9]+):.*"teflow/([a-z_]+)/$|\1:\2|')
    done < <(find "$dir" -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) | sort)
  done
done
if [[ $bad -ne 0 ]]; then
  echo "check_layers: includes against framework/layers.txt (move the shared piece down a layer, or the arrow is a design change: edit layers.txt)"
  exit 1
fi
echo "check_layers: $files files, every include points down or within its layer (framework/layers.txt)"
