#!/usr/bin/env bash
# viewer.run_main: `tools/run-main.sh --viewer` end to end at reduced size (tests/pipeline/scenario_short.yaml, one
# demonstration, two partner behaviours), watched from outside the job's namespace the way a user watches it:
#   - run-main prints the viewer's URL first;
#   - a Foxglove client (run_main_watch.js) stays connected for the whole job and must see STATE from every plant
#     run the job logged (each demonstration, the reproduction, the partner run), with no silence longer than
#     MAX_GAP_S inside a run, and TASK_STATUS in demonstration and reproduction modes;
#   - during the partner runs the page is loaded in headless Chromium (page_probe.js) with viewer.browser_live's
#     checks: the rendered flange within 5 mm of the plant's in every drawn state, >= 20 frames/s, bus-to-page
#     latency p95 <= 100 ms, while the lockstep pipeline runs beside it;
#   - the job's reports are written (IV-B and IV-C) and the viewer stops with the job.
#   run_main.sh SOURCE_DIR BIN_DIR NODE_MODULES ARTEFACT_DIR
set -uo pipefail
SRC=${1:?usage: run_main.sh SOURCE_DIR BIN_DIR NODE_MODULES ARTEFACT_DIR}
export COCARRY_BIN=${2:?bin dir}
export NODE_PATH=${3:?node_modules}
ART=${4:?artefact dir}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
# A plant run is watched at the viewer's stream cap (100 Hz); one second without a state inside a run is a stall
# anyone watching would see, whatever the frame rate.
MAX_GAP_S=1.0
PORT=8765
export COCARRY_VIEWER_PORT=$PORT
WORK=$PWD/run_main
rm -rf "$WORK"
mkdir -p "$WORK" "$ART"
node "$HERE/run_main_watch.js" --url "ws://127.0.0.1:$PORT" --out "$WORK/watch.json" --connect-s 120 >"$WORK/watch.txt" 2>&1 &
watch=$!
"$SRC/tools/run-main.sh" --viewer --no-build --runs-dir "$WORK/runs" --scenario "$SRC/tests/pipeline/scenario_short.yaml" \
  --no-goals --demos 1 --partner "$HERE/partner_one.yaml" --no-plots --stage-timeout-s 300 >"$WORK/main.txt" 2>&1 &
job=$!
# The page, once the partner runs are recorded (their recording appears in the run folder: two reproductions of
# ~6.5 s wall each beside the page; the normal reproduction's log appears under its final name only at its end, and a
# window that began there ran into the gap before the next run, where no state arrives to draw: 16.4-19.2 frames/s).
probe_rc=
for _ in $(seq 1 3000); do
  kill -0 $job 2>/dev/null || break
  if compgen -G "$WORK/runs/*/carry/logs/*/partner_*.lcmlog.repro" >/dev/null; then
    sleep 1
    node "$HERE/page_probe.js" --url "http://127.0.0.1:$PORT/" --seconds 5 \
      --screenshot "$ART/viewer_run_main.png" >"$WORK/probe.json" 2>"$WORK/probe.err"
    probe_rc=$?
    break
  fi
  sleep 0.1
done
wait $job
rc=$?
# run-main stops the viewer at its end: the watcher sees the connection close and writes its summary.
for _ in $(seq 1 100); do kill -0 $watch 2>/dev/null || break; sleep 0.1; done
kill -0 $watch 2>/dev/null && { kill -TERM $watch; fail "the viewer was still serving after the job ended"; }
wait $watch
echo "--- run-main.sh (exit $rc):"; cat "$WORK/main.txt"
echo "--- watcher:"; cat "$WORK/watch.txt"
echo "--- page probe (exit ${probe_rc:-not run}):"; cat "$WORK/probe.json"; tail -5 "$WORK/probe.err"
[[ -n $probe_rc ]] || fail "the reproduction never started (no reproduction log)"
[[ $probe_rc -eq 0 ]] || fail "the page's checks failed during the reproduction"
# 0: all targets met; 3: a target missed (one demonstration at reduced size may miss one; the report says which).
# Anything else is a failed job.
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "run-main.sh exited $rc"
/usr/bin/python3 - "$WORK" "$MAX_GAP_S" <<'PY' || fail "the watched job's checks failed"
import glob, json, os, sys
work, max_gap = sys.argv[1], float(sys.argv[2])
ok = True
def check(cond, msg):
    global ok
    print(("ok   " if cond else "FAIL ") + msg)
    ok = ok and cond
lines = open(os.path.join(work, "main.txt")).read().splitlines()
check(bool(lines) and lines[0].startswith("viewer: http://127.0.0.1:"), f"the URL is printed first: {lines[:1]}")
(stamp,) = glob.glob(os.path.join(work, "runs", "*"))
for rep in ("force-capability/report.md", "carry/report.md"):
    check(os.path.isfile(os.path.join(stamp, rep)), f"{rep} written")
logs = sorted(glob.glob(os.path.join(stamp, "carry", "logs", "**", "*.lcmlog"), recursive=True))
w = json.load(open(os.path.join(work, "watch.json")))
runs = w["runs"]
# Every logged plant run is a run the viewer forwarded; preparation runs add more, never fewer.
big = [r for r in runs if r["states"] >= 100]
check(len(big) >= len(logs), f"{len(big)} watched plant runs (>= 100 states) for {len(logs)} logged runs "
      f"({', '.join(os.path.basename(l) for l in logs)})")
for i, r in enumerate(big):
    check(r["max_gap_s"] <= max_gap, f"run {i}: {r['states']} states over {r['end_s'] - r['start_s']:.1f} s, "
          f"longest silence {r['max_gap_s']:.3f} s (<= {max_gap})")
# robot_command_t MODE_ADMITTANCE (the demonstrations) and MODE_REPRODUCE; gmm_model_t STAGE_LIFT..STAGE_LOWER.
check({1, 4} <= set(w["modes"]), f"TASK_STATUS modes seen: {w['modes']} ({w['task_status']} messages)")
check({1, 2, 3} <= set(w["stages"]), f"reproduction stages seen: {w['stages']}")
sys.exit(0 if ok else 1)
PY
echo PASS
