#!/usr/bin/env bash
# The main job (README): install what is missing, build, then the whole pipeline of the paper's experiment IV-C
# (demonstrations -> learning -> reproduction -> report, then the partner suite) and the force-capability experiment
# IV-B.
# Arguments go to cocarry-run (e.g. --payloads 1 --demos 2). Results: runs/<time>/ (report.md, figures/, logs/).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/build.sh
stamp=$(date +%Y%m%d-%H%M%S)
status=0
build/bin/cocarry-experiment force-capability --out "runs/$stamp/force-capability" || status=$?
# The default partner suite (config/partner_suite.yaml: five behaviours at the run's first payload, 1 kg by default) unless the arguments name one.
partner=(--partner default)
for a in "$@"; do [[ $a == --partner* ]] && partner=(); done
build/bin/cocarry-run --out "runs/$stamp/carry" "${partner[@]}" "$@" || { s=$?; [ $status -eq 0 ] && status=$s; }
echo "results: runs/$stamp (force-capability/report.md, carry/report.md)"
exit $status
