#!/usr/bin/env bash
# The main job (README): install what is missing, build, then the whole pipeline of the paper's experiment IV-C
# (demonstrations -> learning -> reproduction -> report) and the force-capability experiment IV-B.
# Arguments go to cocarry-run (e.g. --payloads 1 --demos 2). Results: runs/<time>/ (report.md, figures/, logs/).
# IV-B and IV-C run at the same time, each in its own private network namespace (cocarry-experiment and cocarry-run
# make one each), and IV-C's payloads in parallel namespaces of their own (cocarry-run --jobs). Both buses are LCM's
# mpudpm (cocarry-run --lcm-url; $COCARRY_LCM_URL for IV-B): lcm-spy cannot watch them (README, "Watching a run").
set -euo pipefail
cd "$(dirname "$0")/.."
tools/build.sh
stamp=$(date +%Y%m%d-%H%M%S)
mkdir -p runs
t0=$(date +%s.%N)
status=0
LCM_DEFAULT_URL=${COCARRY_LCM_URL:-mpudpm://239.255.76.67:7668?ttl=0} \
  build/bin/cocarry-experiment force-capability --out "runs/$stamp/force-capability" > "runs/$stamp.force-capability.txt" 2>&1 &
ivb=$!
build/bin/cocarry-run --out "runs/$stamp/carry" "$@" || status=$?
ivb_status=0
wait $ivb || ivb_status=$?
cat "runs/$stamp.force-capability.txt"
mv "runs/$stamp.force-capability.txt" "runs/$stamp/force-capability/output.txt" 2>/dev/null || true
[ $ivb_status -ne 0 ] && echo "cocarry-experiment force-capability FAILED (exit $ivb_status)" >&2
[ $status -eq 0 ] && status=$ivb_status
echo "results: runs/$stamp (force-capability/report.md, carry/report.md)"
awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { s = b - a; printf "main job wall time (IV-B and IV-C, after the build): %d min %.1f s\n", int(s / 60), s - 60 * int(s / 60) }'
exit $status
