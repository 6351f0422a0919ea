#!/usr/bin/env bash
# Multi-process test (inside a private network namespace, see CocarryNetnsTest.cmake), on the run folder the
# pipeline.reduced test leaves (ctest fixture): the demonstration logs that lcm-logger captured
#  1. train again offline (cocarry-learner --logs, as cocarry-run does): the same models, bit for bit;
#  2. replay each log with the stock lcm-logplayer to a live cocarry-learner (--live): the same models, bit for bit,
#     when no message was lost on the way (the learner's HEALTH and its report count what it dropped).
set -euo pipefail
RUN=${1:?usage: replay_learner.sh RUN_DIR [SEED]}
SEED=${2:-100}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
[[ -d "$RUN/logs" ]] || fail "no run folder at $RUN (pipeline.reduced must run first)"
TAG=$(ls "$RUN/logs" | grep 'kg$' | head -1)
LOGS="$RUN/logs/$TAG"
N=$(ls "$LOGS"/*.lcmlog | wc -l)
[[ $N -ge 1 ]] || fail "no demonstration logs in $LOGS"
WORK=$(mktemp -d)
trap '[[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT; echo "work: $WORK"
ARGS="--seed $SEED --k-lift 10 --k-carry 12 --k-lower 10"

echo "--- 1. offline training again from $N logs in $LOGS"
cocarry-learner --logs "$LOGS" --out "$WORK/offline" $ARGS >"$WORK/offline.txt" 2>&1 || { cat "$WORK/offline.txt"; fail "offline training failed"; }
/usr/bin/python3 "$HERE/compare_models.py" "$RUN/models/$TAG" "$WORK/offline" || fail "offline retraining gave other models"

echo "--- 2. lcm-logplayer -> live cocarry-learner"
# The learner's three channels only, slower than recorded (the logs' timestamps are the wall clock of a lockstep run,
# 3-5x faster than simulated time: all channels at -s 4 lost 9 of 41 490 states, the three at -s 2 lost 26, under a
# parallel ctest; the receive buffer is capped at net.core.rmem_max = 4 MB). Whatever the live learner misses beyond
# the logs' own gaps was lost on the way: it must say so; the models are compared bit for bit when nothing was.
live_replay() {  # speed -> prints the live learner's total missing states
  cat >"$WORK/player.sh" <<PLAY
for f in $LOGS/*.lcmlog; do lcm-logplayer -s $1 -e '^(STATE|DEMO_HANDLE_FT|WRENCH_ESTIMATE)\$' "\$f"; sleep 3; done
PLAY
  rm -rf "$WORK/live"
  cocarry-launch --until cocarry-learner \
    --proc "cocarry-learner=cocarry-learner --live --live-demos $N --live-gap-s 1.5 --live-timeout-s 400 --out $WORK/live $ARGS" \
    --proc "player:nowait,optional=sh $WORK/player.sh" >"$WORK/live.txt" 2>&1 || { tail -40 "$WORK/live.txt" >&2; fail "live learner failed"; }
  grep -E "^cocarry-learner: (live|warning)" "$WORK/live.txt" >&2 || true
  grep -o 'live collection done: [0-9]*' "$WORK/live.txt" | awk '{print $4}'
}
in_logs=$(grep -o '[0-9]* STATE messages missing' "$WORK/offline.txt" | awk '{s += $1} END {print s + 0}')
for speed in 0.5 0.25; do
  live=$(live_replay $speed)
  [[ -n "$live" ]] || fail "the live learner reported no total"
  echo "replay at -s $speed: STATE messages missing: $in_logs in the logs, $live in the live collection"
  [[ "$live" -ge "$in_logs" ]] || fail "the live learner reports fewer gaps than the logs have"
  [[ "$live" -eq "$in_logs" ]] && break
done
if [[ "$live" -gt "$in_logs" ]]; then
  grep -q "warning: live-.* lost" "$WORK/live.txt" || fail "states were lost on the way and the learner did not warn"
  echo "NOTE: $((live - in_logs)) states lost on the way at both speeds (machine load): the learner warned; models not compared"
  echo "PASS"
  exit 0
fi
/usr/bin/python3 "$HERE/compare_models.py" "$RUN/models/$TAG" "$WORK/live" || fail "the live learner on the replayed logs gave other models"
echo "PASS"
