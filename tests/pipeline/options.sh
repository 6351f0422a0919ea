#!/usr/bin/env bash
# cocarry-run's options and failure paths, end to end (inside a private network namespace, see CocarryNetnsTest.cmake).
#   options.sh reuse SCENARIO RUN_DIR  --reuse-demos on a copy of pipeline.reduced's run folder (ctest fixture):
#        refused without an earlier run or with another scenario; with it: the logs are kept byte for byte, nothing
#        new is recorded, training gives the run's models bit for bit (same logs, same seed), the reproduction meets
#        every target (check_pipeline.py); then --stage-timeout-s 1 stops the reproduction with exit 1 naming it.
#   options.sh bic SCENARIO RUN_DIR    --reuse-demos --bic: the training report shows a BIC sweep per stage, the K of
#        each model is the sweep's minimum (computed here from the sweep), the reproduction completes, no safe stop.
#   options.sh logger_fails SCENARIO   an lcm-logger that exits non-zero (PATH shims), at once or after 3 s of
#        recording: exit 1 naming lcm-logger and its exit status, no training, no models.
#   options.sh stage_timeout SCENARIO  --stage-timeout-s 2: the first demonstration cannot finish; exit 1 naming it,
#        within a bounded time (the bound plus the processes' stop grace).
#   options.sh pin_shared SCENARIO RUN_DIR  --reuse-demos --pin-loop shared with a lease directory of its own: the
#        reproduction's loop alone stays unpinned (its line names no core) and meets every target; with a lease held
#        there by another process (flock on a slot file, as CpuLease holds one) it runs on one core (its line names it).
#   options.sh prepare SCENARIO        5 kg, which the scenario's start configuration cannot hold (joint 2): --prepare
#        auto reconfigures (converged, flange drift within 5 mm), demonstrates from the prepared configuration and
#        reproduces; every target met (check_pipeline.py).
set -uo pipefail
CASE=${1:?usage: options.sh reuse|bic|pin_shared|logger_fails|stage_timeout|prepare SCENARIO [RUN_DIR]}
SCENARIO=${2:?usage: options.sh CASE SCENARIO [RUN_DIR]}
RUN=${3:-}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d /tmp/cocarry-pipeline-options.XXXXXX)
trap '[[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT
echo "work: $WORK"

# copy_run DEST: pipeline.reduced's run folder as an earlier run that --reuse-demos continues (its demonstration
# logs, their CSV exports and its scenario), without what the new run must make again: the models, the reproduction,
# the report. (With the logs alone cocarry-run trains and reproduces, then its report fails: the demonstrations' CSV
# exports are made only when a demonstration is recorded.)
copy_run() {
  [[ -d "$RUN/logs" ]] || fail "no run folder at $RUN (pipeline.reduced must run first)"
  mkdir -p "$1"
  cp -a "$RUN/." "$1/" || fail "could not copy $RUN"
  rm -rf "$1/models" "$1/report.json" "$1/report.md" "$1/run_status.json" "$1/figures" "$1"/logs/reproduction_*.lcmlog \
    "$1"/csv/*/reproduction_*
  [[ -n "$(find "$1/logs" -name 'demo_*.lcmlog')" ]] || fail "no demonstration logs in $RUN/logs"
}
# run_pipeline NAME ARGS...: cocarry-run, output in $WORK/NAME.txt (printed), exit status in $rc.
# The main job's transport and recorder (tools/run-main.sh: mpudpm, cocarry-logger record; BENCHMARKS.md "Session 7"),
# except where lcm-logger itself is the subject (logger_fails); the stock tools on udpm are pipeline.reduced's.
transport=(--lcm-url 'mpudpm://239.255.76.67:7668?ttl=0' --recorder cocarry-logger)
[[ $CASE == logger_fails ]] && transport=(--recorder lcm-logger)
run_pipeline() {
  local name=$1
  shift
  echo "--- cocarry-run $*"
  cocarry-run --no-plots "${transport[@]}" "$@" >"$WORK/$name.txt" 2>&1
  rc=$?
  cat "$WORK/$name.txt"
  echo "--- exit status $rc"
}
expect_refusal() {  # NAME PATTERN ARGS...: exit 1 and PATTERN (grep -E) in the output
  local name=$1 pat=$2
  shift 2
  run_pipeline "$name" "$@"
  [[ $rc -eq 1 ]] || fail "$name: exit $rc, expected 1"
  grep -Eq "$pat" "$WORK/$name.txt" || fail "$name: no message matching '$pat'"
}
sums() { (cd "$1" && find logs -name 'demo_*.lcmlog' -print0 | sort -z | xargs -0 sha256sum); }

case $CASE in
  reuse)
    expect_refusal reuse_empty "FAILED: --reuse-demos: .*scenario.yaml not found" \
      --reuse-demos --scenario "$SCENARIO" --out "$WORK/empty"
    copy_run "$WORK/other"
    sed 's/^  lift_height: 0.16 /  lift_height: 0.15 /' "$SCENARIO" >"$WORK/other.yaml"
    cmp -s "$SCENARIO" "$WORK/other.yaml" && fail "could not change the scenario"
    expect_refusal reuse_other_scenario "FAILED: --reuse-demos: the scenario differs" \
      --reuse-demos --scenario "$WORK/other.yaml" --out "$WORK/other"
    copy_run "$WORK/reuse"
    before=$(sums "$WORK/reuse")
    n_before=$(find "$WORK/reuse/logs" -name 'demo_*.lcmlog' | wc -l)
    run_pipeline reuse --reuse-demos --scenario "$SCENARIO" --out "$WORK/reuse"
    [[ $rc -eq 0 ]] || fail "--reuse-demos: exit $rc (0 wanted: every target met)"
    kept=$(grep -c "demonstration [0-9]*/[0-9]*: kept" "$WORK/reuse.txt")
    [[ $kept -eq $n_before ]] || fail "--reuse-demos: $kept demonstrations kept, $n_before logs there"
    grep -q "demonstration [0-9]*/[0-9]*: lift at" "$WORK/reuse.txt" && fail "--reuse-demos: a demonstration ran"
    [[ "$(sums "$WORK/reuse")" == "$before" ]] || fail "--reuse-demos: the demonstration logs changed"
    [[ $(find "$WORK/reuse/logs" -name 'demo_*.lcmlog' | wc -l) -eq $n_before ]] || fail "--reuse-demos: new logs"
    TAG=$(ls "$RUN/models")
    /usr/bin/python3 "$HERE/compare_models.py" "$RUN/models/$TAG" "$WORK/reuse/models/$TAG" ||
      fail "--reuse-demos: training on the same logs gave other models than the run's"
    /usr/bin/python3 "$HERE/check_pipeline.py" "$WORK/reuse" || fail "--reuse-demos: the reproduction's checks failed"
    # The reproduction's stage timeout (wall clock): 1 s is too short for it; the run must fail naming it.
    copy_run "$WORK/timeout"
    run_pipeline repro_timeout --reuse-demos --scenario "$SCENARIO" --out "$WORK/timeout" --stage-timeout-s 1
    [[ $rc -eq 1 ]] || fail "reproduction timeout: exit $rc, expected 1"
    grep -Eq "FAILED: reproduction \(.*\) did not finish in time" "$WORK/repro_timeout.txt" ||
      fail "reproduction timeout: no message naming the reproduction"
    ;;
  pin_shared)
    leases=$WORK/leases
    copy_run "$WORK/alone"
    run_pipeline alone --reuse-demos --scenario "$SCENARIO" --out "$WORK/alone" --pin-loop shared --cpu-lease-dir "$leases"
    [[ $rc -eq 0 ]] || fail "--pin-loop shared, alone: exit $rc (0 wanted: every target met)"
    grep -Eq "reproduction completed in [0-9.]+ s wall$" "$WORK/alone.txt" ||
      fail "--pin-loop shared, alone: the reproduction was pinned ($(grep 'reproduction completed' "$WORK/alone.txt"))"
    # Another holder: a slot file of the directory, locked (CpuLease counts a locked cpuN.K file as a held lease).
    mkdir -p "$leases"
    (
      flock -x 9
      exec sleep 300  # the holder is this process: killing it releases the lock
    ) 9>"$leases/cpu0.0" &
    holder=$!
    trap 'kill "$holder" 2>/dev/null; [[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT
    for _ in $(seq 50); do flock -n -x "$leases/cpu0.0" true 2>/dev/null || break; sleep 0.1; done
    flock -n -x "$leases/cpu0.0" true 2>/dev/null && fail "the test's lease holder did not lock $leases/cpu0.0"
    copy_run "$WORK/shared"
    run_pipeline shared --reuse-demos --scenario "$SCENARIO" --out "$WORK/shared" --pin-loop shared --cpu-lease-dir "$leases"
    kill "$holder" 2>/dev/null
    wait "$holder" 2>/dev/null
    [[ $rc -eq 0 ]] || fail "--pin-loop shared, another lease held: exit $rc"
    grep -Eq "reproduction completed in [0-9.]+ s wall on core [0-9]+$" "$WORK/shared.txt" ||
      fail "--pin-loop shared, another lease held: the reproduction was not pinned ($(grep 'reproduction completed' "$WORK/shared.txt"))"
    ;;
  bic)
    copy_run "$WORK/bic"
    run_pipeline bic --reuse-demos --bic --scenario "$SCENARIO" --out "$WORK/bic"
    [[ $rc -eq 0 || $rc -eq 3 ]] || fail "--bic: exit $rc (a stage failed)"
    TAG=$(ls "$WORK/bic/models")
    /usr/bin/python3 - "$WORK/bic" "$TAG" <<'PY' || fail "--bic: the models are not the BIC choice"
import json, os, sys
run, tag = sys.argv[1], sys.argv[2]
rep = json.load(open(os.path.join(run, "models", tag, "training_report.json")))
ok = rep["options"]["use_bic"] is True
print("use_bic: %s" % rep["options"]["use_bic"])
for st in rep["stages"]:
    sweep = st.get("bic", [])
    ks = [e["k"] for e in sweep]
    best = min(sweep, key=lambda e: e["bic"])["k"] if sweep else None
    model = json.load(open(os.path.join(run, "models", tag, st["stage"] + ".json")))
    good = len(sweep) >= 2 and st["k"] == best and model["num_components"] == best
    print("%s %s: BIC sweep K = %s, minimum at K = %s, report K = %d, model file K = %d" % (
        "PASS" if good else "FAIL", st["stage"], ks, best, st["k"], model["num_components"]))
    ok = ok and good
status = json.load(open(os.path.join(run, "run_status.json")))
for p in status:
    good = p["completed"] and not p["safe_stop"]
    print("%s reproduction %g kg: completed %s, safe stop %s" % ("PASS" if good else "FAIL", p["payload_kg"],
                                                                 p["completed"], p["safe_stop"]))
    ok = ok and good
sys.exit(0 if ok else 1)
PY
    ;;
  logger_fails)
    # Two shims on PATH in front of the real lcm-logger: one that fails at once, one that records for 3 s and then
    # fails during the demonstration (the run must notice when it stops the session).
    real=$(command -v lcm-logger) || fail "lcm-logger not installed (tools/install-deps.sh installs liblcm-bin)"
    mkdir -p "$WORK/shim_now" "$WORK/shim_late"
    printf '#!/bin/sh\necho "lcm-logger (test shim): failing on purpose" >&2\nexit 3\n' >"$WORK/shim_now/lcm-logger"
    printf '#!/bin/sh\n"%s" "$@" &\nsleep 3\nkill -INT $!\nwait $!\necho "lcm-logger (test shim): failing after 3 s" >&2\nexit 3\n' \
      "$real" >"$WORK/shim_late/lcm-logger"
    chmod +x "$WORK/shim_now/lcm-logger" "$WORK/shim_late/lcm-logger"
    for when in now late; do
      PATH="$WORK/shim_$when:$PATH" run_pipeline "logger_$when" --scenario "$SCENARIO" --demos 1 --out "$WORK/lf_$when"
      [[ $rc -eq 1 ]] || fail "failing lcm-logger ($when): exit $rc, expected 1"
      grep -Eq "FAILED: lcm-logger .*exit status 3" "$WORK/logger_$when.txt" ||
        fail "failing lcm-logger ($when): no message naming lcm-logger and its exit status"
      grep -q "training from" "$WORK/logger_$when.txt" && fail "failing lcm-logger ($when): the run went on to train"
      [[ -z "$(ls -A "$WORK/lf_$when/models/"* 2>/dev/null)" ]] || fail "failing lcm-logger ($when): models written"
    done
    # (The late one ends the run at once, "lcm-logger ended unexpectedly": it does not name the log it was writing.)
    ;;
  stage_timeout)
    t0=$SECONDS
    run_pipeline stage_timeout --scenario "$SCENARIO" --demos 1 --out "$WORK/st" --stage-timeout-s 2
    took=$((SECONDS - t0))
    [[ $rc -eq 1 ]] || fail "stage timeout: exit $rc, expected 1"
    grep -Eq "FAILED: demonstration 1(/[0-9]+)? \(.*\) did not finish in 2 s" "$WORK/stage_timeout.txt" ||
      fail "stage timeout: no message naming the demonstration and the bound"
    # The bound, plus stopping the session: lcm-logger gets 30 s to write its backlog, the others their grace
    # (pipeline.cpp kLoggerStop, session stop); 60 s more is a run that did not stop at its bound.
    [[ $took -le 62 ]] || fail "stage timeout: the run took $took s with a 2 s stage bound"
    echo "stage timeout: failed as it must after $took s"
    ;;
  prepare)
    # 4 kg: the start holds its share at 0.97 of joint 2's limit, over --prepare-torque-ratio 0.9 (at q0 its lift
    # raised capacity_exceeded and missed the force target, 12 %); 5 kg: beyond it. One reconfiguration for both.
    run_pipeline prepare --scenario "$SCENARIO" --payloads 4 5 --jobs 1 --out "$WORK/prep"
    grep -Eq "preparing: payload 4 kg: holding its share at the start configuration takes .* of its limit" \
      "$WORK/prepare.txt" || fail "--prepare auto: 4 kg was not prepared (near joint 2's limit at the start)"
    grep -q "prepared: converged" "$WORK/prepare.txt" || fail "--prepare auto: the reconfiguration did not converge"
    [[ -f "$WORK/prep/scenario_prepared.yaml" ]] || fail "--prepare auto: no scenario_prepared.yaml"
    /usr/bin/python3 - "$WORK/prep" <<'PY' || fail "--prepare auto: the payloads' trials did not start prepared"
import json, os, sys
st = json.load(open(os.path.join(sys.argv[1], "run_status.json")))
ok = all(p["scenario"].endswith("scenario_prepared.yaml") for p in st) and len(st) == 2
print("trials ran from: %s" % [p["scenario"] for p in st])
sys.exit(0 if ok else 1)
PY
    /usr/bin/python3 "$HERE/check_pipeline.py" "$WORK/prep" || fail "--prepare auto: the reproduction's checks failed"
    [[ $rc -eq 0 ]] || fail "--prepare auto: exit $rc (3: the report says a target was missed)"
    ;;
  *) fail "unknown case $CASE" ;;
esac
echo PASS
