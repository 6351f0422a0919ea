#!/usr/bin/env bash
# viewer.browser_live / viewer.browser_log: the page in headless Chromium against a running system or a log.
#   live: plant (real-time clock, the demonstrator and the user carrying 1 kg by the scenario's script) + observer
#         + controller (admittance) + cocarry-viewer; the page is loaded, probed (page_probe.js) and photographed.
#   log:  the same system is recorded first (lcm-logger, 8 s), then `cocarry-viewer --log` serves the file with no
#         bus; the page is probed the same way, and pause / speed / seek are exercised through the page.
# Checks (page_probe.js): rendered flange within 5 mm of the plant's flange (robot_state_t.ee_pose_task) in every
# drawn state, >= 20 frames/s, bus-to-page latency p95 <= 100 ms. The screenshot is kept in ARTEFACT_DIR.
#   browser.sh BIN_DIR MODE ARTEFACT_DIR NODE_MODULES
set -uo pipefail
BIN=${1:?usage: browser.sh BIN_DIR live|log ARTEFACT_DIR NODE_MODULES}
MODE=${2:?mode}
ART=${3:?artefact dir}
export NODE_PATH=${4:?node_modules}
HERE=$(cd "$(dirname "$0")" && pwd)
source "$HERE/../faults/lib.sh"
mkdir -p "$ART"
PORT=8765

wait_http() {
  for _ in $(seq 1 100); do
    curl -sf "http://127.0.0.1:$PORT/api/stats" >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  return 1
}

system() {
  start plant "$BIN/cocarry-plant" --clock realtime --people demo --payload 1 --script-start-s 0.5
  start observer "$BIN/cocarry-observer"
  start controller "$BIN/cocarry-controller" --mode admittance
}

# Every check is asserted, the frame rate and the latency too: measured over the probe's window (8 s live, 6 s from
# the log) after the page has drawn its first states, as the issue states them (>= 20 frames/s, p95 <= 100 ms).
# COCARRY_VIEWER_PROBE_ARGS adds page_probe.js options (e.g. --profile FILE, --trace FILE) to look at a run.

if [[ $MODE == live ]]; then
  note "plant (real time, demonstration with 1 kg) + observer + controller + viewer"
  system
  start viewer "$BIN/cocarry-viewer" --port $PORT
  wait_http || fail "the viewer does not answer on port $PORT"
  sleep 3  # into the lift
  node "$HERE/page_probe.js" --url "http://127.0.0.1:$PORT/" --seconds 8 ${COCARRY_VIEWER_PROBE_ARGS:-} --screenshot "$ART/viewer_live.png" \
    | tee "$WORK/probe.json"
  rc=${PIPESTATUS[0]}
else
  note "record 10 s of the system, then serve the log"
  system
  start logger lcm-logger --quiet -f "$WORK/run.lcmlog"
  sleep 10
  kill -INT "$(bgpid logger)"
  for _ in $(seq 1 100); do kill -0 "$(bgpid logger)" 2>/dev/null || break; sleep 0.1; done
  for p in plant observer controller; do kill -TERM "$(bgpid $p)" 2>/dev/null; done
  sleep 0.5
  [[ -s "$WORK/run.lcmlog" ]] || fail "no log recorded"
  start viewer "$BIN/cocarry-viewer" --port $PORT --log "$WORK/run.lcmlog"
  wait_http || fail "the viewer (--log) does not answer on port $PORT"
  node "$HERE/page_probe.js" --url "http://127.0.0.1:$PORT/" --seconds 6 ${COCARRY_VIEWER_PROBE_ARGS:-} --log-controls \
    --screenshot "$ART/viewer_log.png" | tee "$WORK/probe.json"
  rc=${PIPESTATUS[0]}
fi
kill -0 "$(bgpid viewer)" 2>/dev/null || fail "the viewer died"
curl -s "http://127.0.0.1:$PORT/api/stats"; echo
[[ $rc -eq 0 ]] || fail "page checks failed"
echo PASS
