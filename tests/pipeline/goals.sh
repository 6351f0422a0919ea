#!/usr/bin/env bash
# pipeline.goals_lockstep / pipeline.goals_realtime (inside a private network namespace, see CocarryNetnsTest.cmake):
# cocarry-run --goals: demonstrations to the goal set's four goals, the TP carry trained by cocarry-learner and
# published on TPGMM_MODEL, and per test goal a reproduction with cocarry-perception observing the goal marker (GOAL at
# 15 Hz, 50-100 ms latency, 1 cm noise, 5 % dropouts) beside a reference demonstration; cocarry-fault-probe watches the
# commands throughout (--check-steps: no velocity step, ratio <= 1). Then check_goals.py: none refused, every task
# completed, every test goal placed within 5 cm (the jumping one: of its new goal).
# A goal set the run cannot use is refused before anything moves (lockstep only).
#   goals.sh lockstep SCENARIO GOALS RUN_DIR [CHECK_ARGS]  records the demonstrations into RUN_DIR (kept for the next)
#   goals.sh realtime SCENARIO GOALS RUN_DIR [CHECK_ARGS]  a copy of RUN_DIR's demonstrations (--reuse-demos), real time
#   goals.sh reuse SCENARIO GOALS RUN_DIR [CHECK_ARGS]     the same in lockstep (pipeline.goals_limits)
# CHECK_ARGS go to check_goals.py (--measured-only INDEX: a goal beyond the demonstrated region).
set -uo pipefail
CLOCK=${1:?usage: goals.sh lockstep|realtime|reuse SCENARIO GOALS RUN_DIR [CHECK_ARGS]}
SCENARIO=${2:?usage}
GOALS=${3:?usage}
RUN=${4:?usage}
shift 4
CHECK_ARGS=("$@")
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d /tmp/cocarry-pipeline-goals.XXXXXX)
trap '[[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT
echo "work: $WORK"
# The main job's transport and recorder (tools/run-main.sh): mpudpm wakes each process only for its channels and
# cocarry-logger never drops for a full queue; about a third less CPU per lockstep tick than udpm + lcm-logger
# (BENCHMARKS.md, "Session 7"). The stock tools on udpm are pipeline.reduced's. LCM_DEFAULT_URL reaches the fault
# probe and every process cocarry-run starts.
export LCM_DEFAULT_URL='mpudpm://239.255.76.67:7668?ttl=0'
args=(--scenario "$SCENARIO" --goals "$GOALS" --payloads 3 --jobs 1 --stage-timeout-s 400 --no-plots
      --recorder cocarry-logger)
if [[ "$CLOCK" == lockstep ]]; then
  rm -rf "$RUN"
  OUT=$RUN
  printf 'demonstrate: [[0.3, -0.5, 0]]\ntest: [[0.4, -0.6, 0]]\n' >"$WORK/one_demo.yaml"
  printf 'demonstrate: [[0.3, -0.5, 0], [0.5, -0.5, 0]]\ntest: [[0.4, -0.6, 0]]\ngoal: 1\n' >"$WORK/bad_key.yaml"
  printf 'payload_kg: 5\ndemonstrate: [[0.3, -0.5, 0], [0.5, -0.5, 0]]\ntest: [[0.4, -0.6, 0]]\n' >"$WORK/bad_payload.yaml"
  printf 'demonstrate: [[0.3, -0.5, 0], [0.5, -0.5, 0]]\ntest: [[0.4, -0.6, 0]]\nobstacles: [[0.5, 0.1, 0]]\n' >"$WORK/bad_obstacle.yaml"
  for bad in one_demo:"needs >= 2 goals" bad_key:"unknown key 'goal'" bad_payload:"asks for 5 kg" \
             bad_obstacle:"obstacles\[0\]: r must be in"; do
    f=${bad%%:*}
    pat=${bad#*:}
    cocarry-run --scenario "$SCENARIO" --goals "$WORK/$f.yaml" --payloads 3 --out "$WORK/bad" >"$WORK/$f.txt" 2>&1
    rc=$?
    cat "$WORK/$f.txt"
    [[ $rc -eq 1 ]] || fail "$f: exit $rc, expected 1"
    grep -q "$pat" "$WORK/$f.txt" || fail "$f: no message matching '$pat'"
  done
elif [[ "$CLOCK" == realtime || "$CLOCK" == reuse ]]; then
  [[ -d "$RUN/logs" ]] || fail "no run folder at $RUN (pipeline.goals_lockstep must run first)"
  OUT=$WORK/run
  # What --reuse-demos reads: the scenario, the demonstration logs (the learner trains on every log there) and their
  # CSV (the flange's start); not the lockstep run's reproductions (about 0.8 GB of logs).
  mkdir -p "$OUT/csv" "$OUT/logs" && cp -a "$RUN"/scenario*.yaml "$OUT/" || fail "could not copy $RUN"
  for d in "$RUN"/logs/*/; do
    tag=$(basename "$d")
    mkdir -p "$OUT/logs/$tag" "$OUT/csv/$tag"
    cp -a "$d"demo_*.lcmlog "$OUT/logs/$tag/" && cp -a "$RUN/csv/$tag"/demo_* "$OUT/csv/$tag/" ||
      fail "could not copy the demonstrations of $tag from $RUN"
  done
  # The single-frame comparison (the normal reproduction) is pipeline.goals_lockstep's: not repeated here.
  args+=(--reuse-demos --no-single-frame)
  [[ "$CLOCK" == realtime ]] && args+=(--clock realtime)
else
  fail "clock must be lockstep, realtime or reuse, not $CLOCK"
fi
# The probe on the same bus for the whole run; the controller's default rate limits (arm 5 rad/s^2, wheels 40).
cocarry-fault-probe --duration-s 3000 --stop-file "$WORK/stop" --check-steps >"$WORK/probe.txt" 2>&1 &
probe=$!
cocarry-run "${args[@]}" --out "$OUT" 2>&1 | tee "$WORK/run.txt"
rc=${PIPESTATUS[0]}
touch "$WORK/stop"
wait $probe
prc=$?
cat "$WORK/probe.txt"
[[ -f "$OUT/report.json" ]] || fail "cocarry-run exited $rc and wrote no report.json"
/usr/bin/python3 "$HERE/check_goals.py" "$OUT" "${CHECK_ARGS[@]}" || fail "the report's goals section (see above)"
[[ $prc -eq 0 ]] || fail "cocarry-fault-probe: exit $prc (a velocity step or a failed check, see above)"
# 0 or 3 (a normal-reproduction target missed is pipeline.reduced's business); 1 means a stage failed.
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "cocarry-run exited $rc"
echo PASS
