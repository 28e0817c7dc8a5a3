#!/usr/bin/env bash
# Fails when a framework file includes a layer above its own (framework/layers.txt lists the
# allowed arrows), or a plugin includes a layer outside the `plugins` entry (the engine's stages —
# eval, train, run, dist — are not for plugins). Usage:
#   framework/check_layers.sh [FRAMEWORK_DIR [PLUGIN_DIR...]]
# PLUGIN_DIRs default to the plugins/ and examples/ folders beside FRAMEWORK_DIR. Prints every
# offending include as file:line, the arrow and the allowed ones, and exits 1; exits 0 with a
# one-line summary.
set -euo pipefail
root="${1:-$(dirname "$0")}"
if [[ $# -ge 2 ]]; then
  plugin_dirs=("${@:2}")
else
  plugin_dirs=()
  for d in "$root/../plugins" "$root/../examples"; do [[ -d "$d" ]] && plugin_dirs+=("$d"); done
fi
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
# check_sources LAYER SHOWN_AS PREFIX FOLDER...: every source under the folders may include only
# the layers `LAYER` lists; an offending include is printed as file:line (PREFIX stripped) with
# SHOWN_AS and the allowed layers.
check_sources() {
  local layer=$1 shown_as=$2 prefix=$3
  shift 3
  local file number target
  while IFS= read -r file; do
    files=$((files + 1))
    while IFS=: read -r number target; do
      [[ "${allowed[$layer]}" == *" $target "* ]] && continue
      local shown=${allowed[$layer]/ plugins / }  # the plugins' entry lists what they include
      echo "${file#"$prefix"}:$number: $shown_as includes teflow/$target/ (allowed:${shown% })"
      bad=1
    done < <(grep -n -o '^[[:space:]]*#[[:space:]]*include[[:space:]]*"teflow/[a-z_]*/' "$file" |
             sed -E 's|^([0-9]+):.*"teflow/([a-z_]+)/$|\1:\2|')
  done < <(find "$@" -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) | sort)
}
for base in "$root/include/teflow" "$root/src"; do
  for dir in "$base"/*/; do
    layer="$(basename "$dir")"
    [[ "$layer" == pch ]] && continue  # the precompiled-header translation unit: LibTorch only
    if [[ -z "${allowed[$layer]+set}" ]]; then
      echo "check_layers: ${dir#"$root"/} is layer '$layer', which $layers does not list (add it with the layers it may include)"
      bad=1
      continue
    fi
    check_sources "$layer" "layer $layer" "$root/" "$dir"
  done
done
# Plugins: every source of the plugin folders, as the one layer `plugins`.
if [[ ${#plugin_dirs[@]} -gt 0 ]]; then
  if [[ -z "${allowed[plugins]+set}" ]]; then
    echo "check_layers: $layers has no 'plugins' entry (the layers a plugin may include)"
    bad=1
  else
    check_sources plugins plugin "$root/../" "${plugin_dirs[@]}"
  fi
fi
if [[ $bad -ne 0 ]]; then
  echo "check_layers: includes against framework/layers.txt (move the shared piece down a layer, or the arrow is a design change: edit layers.txt)"
  exit 1
fi
echo "check_layers: $files files, every include points down or within its layer, and every plugin's to the layers it may use (framework/layers.txt)"
