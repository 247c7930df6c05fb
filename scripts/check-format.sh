#!/usr/bin/env bash
# Checks that every tracked C++ source (.cc, .h, .inc) is formatted as the
# repository's .clang-format says, with Debian's clang-format 14; prints the
# files that are not and exits 1 if there are any. With --fix, formats them
# in place instead.
# Usage: scripts/check-format.sh [--help] [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
case "${1:-}" in
  -h | --help) sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  --fix) fix=1 ;;
  "") ;;
  *) echo "check-format.sh: unknown argument '$1'" >&2; exit 2 ;;
esac
scripts/install-packages.sh check-format.sh clang-format-14

mapfile -t files < <(git ls-files '*.cc' '*.h' '*.inc')
if ((fix)); then
  clang-format-14 -i "${files[@]}"
  exit 0
fi
unformatted=()
for f in "${files[@]}"; do
  clang-format-14 --dry-run -Werror "$f" >/dev/null 2>&1 || unformatted+=("$f")
done
if ((${#unformatted[@]})); then
  printf 'check-format.sh: not formatted (scripts/check-format.sh --fix):\n' >&2
  printf '  %s\n' "${unformatted[@]}" >&2
  exit 1
fi
echo "check-format.sh: ${#files[@]} files formatted"
