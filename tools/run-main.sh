#!/usr/bin/env bash
# The main job (README): install what is missing, build, then the whole pipeline of the paper's experiment IV-C
# (demonstrations -> learning -> reproduction -> report, then the partner suite) and the force-capability experiment
# IV-B.
# Arguments go to cocarry-run (e.g. --payloads 1 --demos 2). Results: runs/<time>/ (report.md, figures/, logs/).
# --viewer: also serve the live 3D view (cocarry-viewer) on http://127.0.0.1:${COCARRY_VIEWER_PORT:-8765}/ for the
# whole run: both experiments then run in one private namespace, which the viewer joins after opening its port on
# the host (docs/viewer.md).
# IV-C's payloads run in parallel private namespaces of their own (cocarry-run --jobs, one per core by default).
set -euo pipefail
cd "$(dirname "$0")/.."
viewer=0
args=()
for a in "$@"; do
  if [[ $a == --viewer ]]; then viewer=1; else args+=("$a"); fi
done
# The viewer joins one namespace: the payloads then run there one after another (cocarry-run --jobs 1), not in
# namespaces of their own it could not see.
if [[ $viewer -eq 1 ]]; then
  jobs_given=0
  for a in ${args[@]+"${args[@]}"}; do [[ $a == --jobs* ]] && jobs_given=1; done
  [[ $jobs_given -eq 0 ]] && args+=(--jobs 1)
fi
tools/build.sh
stamp=$(date +%Y%m%d-%H%M%S)
experiments() {
  local status=0
  build/bin/cocarry-experiment force-capability --out "runs/$stamp/force-capability" || status=$?
  # The default partner suite (config/partner_suite.yaml: its behaviours at the run's first payload) unless the
  # arguments name one.
  local partner=(--partner default) a
  for a in "$@"; do [[ $a == --partner* ]] && partner=(); done
  build/bin/cocarry-run --out "runs/$stamp/carry" "${partner[@]}" "$@" || { s=$?; [ $status -eq 0 ] && status=$s; }
  return $status
}
mkdir -p runs
t0=$(date +%s.%N)
status=0
if [[ $viewer -eq 1 ]]; then
  port=${COCARRY_VIEWER_PORT:-8765}
  echo "viewer: http://127.0.0.1:$port/ (live for the whole run)"
  # One namespace for both experiments: cocarry-netns execs in place, so the background pid is the namespace's.
  export -f experiments
  export stamp
  build/bin/cocarry-netns -- bash -c 'experiments "$@"' run-main ${args[@]+"${args[@]}"} &
  inner=$!
  build/bin/cocarry-viewer --port "$port" --netns "/proc/$inner/ns/net" --netns-wait-s 30 &
  vpid=$!
  wait $inner || status=$?
  kill -INT $vpid 2>/dev/null || true
  wait $vpid 2>/dev/null || true
else
  experiments ${args[@]+"${args[@]}"} || status=$?
fi
echo "results: runs/$stamp (force-capability/report.md, carry/report.md; logs/ keeps every run's .lcmlog for cocarry-viewer --log)"
awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { s = b - a; printf "main job wall time (IV-B and IV-C, after the build): %d min %.1f s\n", int(s / 60), s - 60 * int(s / 60) }'
exit $status
