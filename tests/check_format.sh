#!/usr/bin/env bash
# Fails when a C++ file differs from what clang-format makes of it under the repository's
# .clang-format (Google style, 100 columns). Usage: tests/check_format.sh [DIR...]; the default is
# the repository's framework/ plugins/ examples/ tests/ bench/ (without the check's own
# misformatted fixture).
# Lists each file that differs with its first differing lines and exits 1; exits 77 (ctest: skipped)
# when clang-format is not installed (setup.sh installs it).
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if ! command -v clang-format > /dev/null; then
  echo "check_format: clang-format not found; skipped (setup.sh installs it: apt-get install clang-format)"
  exit 77
fi
if [[ $# -gt 0 ]]; then
  dirs=("$@")
  exclude='^$'
else
  dirs=("$root/framework" "$root/plugins" "$root/examples" "$root/tests" "$root/bench")
  exclude='/format_fixture/'
fi
bad=0
count=0
while IFS= read -r file; do
  count=$((count + 1))
  if ! clang-format --style=file "$file" | cmp -s "$file" -; then
    bad=$((bad + 1))
    echo "${file#"$root"/}: not clang-formatted; first differences:"
    clang-format --style=file "$file" | diff "$file" - | head -8 | sed 's/^/    /'
  fi
done < <(find "${dirs[@]}" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) | grep -v -E "$exclude" | sort)
if [[ $bad -gt 0 ]]; then
  echo "check_format: $bad of $count files differ from $(clang-format --version | head -1);" \
       "fix with: clang-format -i FILE (the repository's .clang-format applies)"
  exit 1
fi
echo "check_format: $count files, all clang-formatted ($(clang-format --version | head -1))"
