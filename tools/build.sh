#!/usr/bin/env bash
# Installs what is missing (Debian packages), configures and builds cocarry into ./build. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${COCARRY_CMAKE_ARGS:-} > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$jobs" >> build.log 2>&1 || { grep -E "error|Error" build.log | head -40; echo "build failed: see build.log" >&2; exit 1; }
echo "build: ok (build/bin)"
