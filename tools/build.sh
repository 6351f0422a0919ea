#!/usr/bin/env bash
# Installs what is missing (Debian packages), configures and builds cocarry into ./build. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
launcher=()
# A developer's ccache, when there is one, is used (CI has none: a clean build).
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" ${COCARRY_CMAKE_ARGS:-} > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$jobs" >> build.log 2>&1 || { grep -E "error|Error" build.log | head -40; echo "build failed: see build.log" >&2; exit 1; }
echo "build: ok (build/bin)"
