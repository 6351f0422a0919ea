#!/usr/bin/env bash
# The test command (README, .ci/run): install what is missing, build, check formatting, run every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/build.sh
tools/check-format.sh
cd build
ctest -j"$(nproc 2>/dev/null || echo 2)" --output-on-failure --timeout 600 "$@"
