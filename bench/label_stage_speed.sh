#!/bin/sh
# Label-stage throughput on one process and on N ranks of this machine: `teflow label` (the
# experiment's chain, DUFOMap + HDBSCAN for the shipped files) over the train split of a profile,
# timed end to end including start-up and rendezvous. The scenes are generated (or opened) once
# beforehand and not timed; each timed run starts from an empty label folder.
#
#   bench/label_stage_speed.sh [--scenes S] [--ranks N] [--profile P] [--experiment FILE] [--build DIR]
#
# Defaults: 8 scenes of the cpu profile, 2 ranks, experiments/ablate_pool.yaml, build/. One process
# uses all cores; each of the N ranks cores / N (what --nproc gives them).
set -eu
scenes=8 ranks=2 profile=cpu experiment=experiments/ablate_pool.yaml build=build
while [ $# -gt 0 ]; do
  case "$1" in
    --scenes) scenes=$2 ;;
    --ranks) ranks=$2 ;;
    --profile) profile=$2 ;;
    --experiment) experiment=$2 ;;
    --build) build=$2 ;;
    *) echo "usage: $0 [--scenes S] [--ranks N] [--profile P] [--experiment FILE] [--build DIR]" >&2; exit 2 ;;
  esac
  shift 2
done
teflow=$build/bin/teflow
[ -x "$teflow" ] || { echo "$0: $teflow not found (build first, or pass --build DIR)" >&2; exit 1; }
cache=$(mktemp -d "${TMPDIR:-/tmp}/teflow-label-speed.XXXXXX")
trap 'rm -rf "$cache"' EXIT
label() {  # extra arguments...
  "$teflow" label "$experiment" --profile "$profile" --set data.train_scenes="$scenes" --set data.cache_dir="$cache" \
    --set runtime.threads=0 "$@" > "$cache/last.log" 2>&1 || { cat "$cache/last.log" >&2; exit 1; }
}
seconds() {  # extra arguments...: time one labelling of every scene from an empty label folder
  rm -rf "$cache"/labels-*
  start=$(date +%s.%N)
  label "$@"
  end=$(date +%s.%N)
  grep -q "$scenes scene(s) labelled" "$cache/last.log" || { cat "$cache/last.log" >&2; exit 1; }
  awk "BEGIN { print $end - $start }"
}
label  # the scenes themselves, once (not timed)
frames=$(grep -o "$scenes scenes x [0-9]* frames" "$cache/last.log" | head -1 | awk '{print $4}')
one=$(seconds)
many=$(seconds --nproc "$ranks")
echo "label stage, $experiment --profile $profile: $scenes scenes x $frames frames, $(nproc) cores, $(date -u +%F)"
printf "%-22s %10s %14s %10s\n" "processes" "seconds" "scenes/min" "speed-up"
awk -v s="$scenes" -v one="$one" -v many="$many" -v r="$ranks" 'BEGIN {
  printf "%-22s %10.1f %14.2f %10.2f\n", "1 x all cores", one, 60 * s / one, 1
  printf "%-22s %10.1f %14.2f %10.2f\n", r " ranks (--nproc)", many, 60 * s / many, one / many
}'
