#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer + UndefinedBehaviorSanitizer) and runs
# each for a bounded time, seeded from the test fixtures and the shipped experiment files.
#   tests/fuzz/run.sh [SECONDS_PER_TARGET=60] [BUILD_DIR=build-fuzz] [TARGET...]
# Exit 0 when every target ran its time with no crash, leak, timeout or out-of-memory; otherwise
# non-zero, with the reproducer libFuzzer wrote (crash-*, leak-*, timeout-*) in BUILD_DIR/findings/.
# Without clang++ it says so and exits 0 (CI runs it where clang is installed).
set -euo pipefail
seconds=${1:-60}
build=${2:-build-fuzz}
shift $(( $# > 2 ? 2 : $# )) || true
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
if ! command -v clang++ > /dev/null; then
  echo "fuzz: clang++ not found; skipped (apt-get install clang to run the fuzzers)"
  exit 0
fi
build=$(mkdir -p "$build" && cd "$build" && pwd)
probe="$build/probe.cpp"
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' > "$probe"
if ! clang++ -fsanitize=fuzzer,address,undefined "$probe" -o "$build/probe" 2> "$build/probe.log"; then
  echo "fuzz: clang++ cannot link libFuzzer with the sanitizers here (see $build/probe.log); skipped"
  exit 0
fi
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_index_pickle fuzz_yaml_config fuzz_kitti fuzz_h5_scene)
CXX=clang++ cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build/cmake.log" 2>&1 ||
  { cat "$build/cmake.log"; exit 1; }
ninja -C "$build" -j"${FUZZ_JOBS:-2}" "${targets[@]}"
mkdir -p "$build/findings"

# Seeds: what each reader reads in the tests and the shipped files.
seed_dir() {
  local t=$1 d="$build/seeds/$1"
  rm -rf "$d" && mkdir -p "$d"
  case $t in
    fuzz_index_pickle) cp "$root"/tests/data/fixtures/*.pkl "$d/" ;;
    fuzz_yaml_config) cp "$root"/tests/framework/fixtures/*.yaml "$root"/experiments/*.yaml "$root"/experiments/base/*.yaml "$d/" ;;
    fuzz_kitti)  # calib, poses, times and a 2-point scan, joined by 0xFF as the target splits them
      { printf 'P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 0 -1 0 0 0 0 -1 0 1 0 0 0\n'; printf '\xff';
        printf '1 0 0 0 0 1 0 0 0 0 1 0\n'; printf '\xff'; printf '0.0\n'; printf '\xff';
        printf '\x00\x00\x80\x3f\x00\x00\x00\x40\x00\x00\x40\x40\x00\x00\x00\x00'
        printf '\x00\x00\x80\x40\x00\x00\xa0\x40\x00\x00\xc0\x40\x00\x00\x00\x00'; } > "$d/sequence" ;;
    fuzz_h5_scene) printf '\x02\x00\x05\x00\x00\x02\x03\x03\x01\x01\x02\x04\x04\x00\x00\x00\x01\x00\x05\x00\x00\x02\x03\x03' > "$d/frames" ;;
  esac
  echo "$d"
}

status=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  seeds=$(seed_dir "$t")
  log="$build/$t.log"
  echo "fuzz: $t for ${seconds} s (corpus $corpus, log $log)"
  if (cd "$build/findings" && ASAN_OPTIONS=detect_leaks=1 "$build/$t" "$corpus" "$seeds" \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=65536 -print_final_stats=1) > "$log" 2>&1; then
    echo "fuzz: $t: $(grep -m1 -o 'Done [0-9]* runs in [0-9]* second' "$log" || echo 'done'), no crash"
  else
    status=1
    echo "fuzz: $t FAILED; the last lines of $log:"
    tail -40 "$log"
  fi
done
exit $status
