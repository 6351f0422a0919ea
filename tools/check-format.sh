#!/usr/bin/env bash
# Fails if any project C++ file differs from .clang-format. Fix with: tools/check-format.sh --fix
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' 2>/dev/null || find common sim processes tools tests bench fuzz -name '*.[ch]pp')
[ ${#files[@]} -gt 0 ] || exit 0
if [ "${1:-}" = "--fix" ]; then clang-format -i "${files[@]}"; exit 0; fi
if ! clang-format --dry-run --Werror "${files[@]}" 2> format.log; then
  grep -E "^[^ ].*error:" format.log | cut -d: -f1 | sort -u | sed 's/^/not formatted: /' >&2
  echo "formatting check failed (run tools/check-format.sh --fix)" >&2
  exit 1
fi
echo "format: ok (${#files[@]} files)"
