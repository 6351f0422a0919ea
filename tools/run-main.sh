#!/usr/bin/env bash
# The main job (README): install what is missing, build, then the whole pipeline of the paper's experiment IV-C
# (demonstrations -> learning -> reproduction -> report) and the force-capability experiment IV-B.
# Arguments go to cocarry-run (e.g. --payloads 1 --demos 2). Results: runs/<time>/ (report.md, figures/, logs/).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/build.sh
stamp=$(date +%Y%m%d-%H%M%S)
status=0
build/bin/cocarry-experiment force-capability --out "runs/$stamp/force-capability" || status=$?
build/bin/cocarry-run --out "runs/$stamp/carry" "$@" || { s=$?; [ $status -eq 0 ] && status=$s; }
echo "results: runs/$stamp (force-capability/report.md, carry/report.md)"
exit $status
