#!/usr/bin/env bash
# Runs cocarry-bench-loop inside a fresh private network namespace.
#   bench/loop/run-bench-loop.sh [BIN_DIR] [cocarry-bench-loop options...]
# BIN_DIR defaults to build/bin of this source tree; results go to ./bench_loop.json unless --out is given.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BIN=${1:-$ROOT/build/bin}
[[ $# -gt 0 ]] && shift
[[ -x "$BIN/cocarry-bench-loop" ]] || { echo "run-bench-loop: $BIN/cocarry-bench-loop not built" >&2; exit 2; }
exec "$ROOT/tools/netns/cocarry-netns" --fresh -- "$BIN/cocarry-bench-loop" "$@"
