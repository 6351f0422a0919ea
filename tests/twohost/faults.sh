#!/usr/bin/env bash
# Faults across the two-host link (RELIABILITY.md, "Two hosts"). Runs inside a private namespace
# (cocarry_add_netns_test), where cocarry-twohost builds the robot, workstation and link namespaces.
#   faults.sh CASE RUN_DIR     RUN_DIR: twohost.pipeline's run folder (its models, for the reproduction cases)
# The robot host runs a real-time plant (1 kHz), the observer and the controller; lcm-logger records on BOTH hosts:
# the robot's own log is the reference (what the robot did), the workstation's shows what crossed the link.
#   loss_1pct, loss_10pct  independent loss on the link; admittance (holding still), 10 s
#   delay_20ms             20 ms +- 1 ms one way; admittance, 10 s
#   link_down              the link down for 5 s during a reproduction on the pipeline's models
#   model_while_down       the link down while the learner ships the models; up 3 s later
#   workstation_restart    the workstation's learner and logger killed (-9) during a reproduction, restarted 2 s later
# Every case asserts on the robot's side: the loop at the plant's rate (RT_FACTOR x 1 kHz, within 2 %), no FAULT on
# its bus (model_while_down: but the plant's designed hold while no model has come) and the controller never in safe
# stop; and what the link case predicts on the workstation's side (check_faults.py, each tolerance derived there).
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
if [[ "${1:-}" != --inner ]]; then
  CASE=${1:?usage: faults.sh CASE RUN_DIR}
  RUN=${2:?usage: faults.sh CASE RUN_DIR}
  case $CASE in
    loss_1pct) link=(--delay-ms 2 --jitter-ms 1 --loss-pct 1) ;;
    loss_10pct) link=(--delay-ms 2 --jitter-ms 1 --loss-pct 10) ;;
    delay_20ms) link=(--delay-ms 20 --jitter-ms 1) ;;
    link_down | model_while_down | workstation_restart) link=(--delay-ms 2 --jitter-ms 1) ;;
    *) echo "faults.sh: unknown case $CASE" >&2; exit 2 ;;
  esac
  exec cocarry-twohost "${link[@]}" -- "$0" --inner "$CASE" "$RUN" "${link[*]}"
fi
CASE=$2
RUN=$3
LINK=$4
source "$HERE/common.sh"
W=$PWD/faults_$CASE
rm -rf "$W"
mkdir -p "$W"
cleanup() { for p in "${bg_pids[@]}"; do kill -TERM "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
echo "case $CASE, link: $LINK; robot $COCARRY_ROBOT_NS, workstation $COCARRY_WORKSTATION_NS; work dir $W"

reproduce=0
[[ $CASE == link_down || $CASE == model_while_down || $CASE == workstation_restart ]] && reproduce=1
if [[ $reproduce -eq 1 ]]; then
  MODELS=$RUN/models/3kg
  [[ -f $MODELS/lift.json && -f $RUN/scenario.yaml ]] || fail "no models in $MODELS (twohost.pipeline makes them)"
fi

# --- the loggers first: on the robot (reference) and on the workstation
# cocarry-logger record (lcm-logger's file format, a 10^6-message queue, reports the kernel's drops): what is lost
# is then the link's doing, not the stock logger's 30-message queue (that one is twohost.stock_tools').
# The robot's processes run at a real-time priority (SCHED_FIFO 20, as a robot's control computer runs its loop), the
# loggers at 10 (their receive times are the measurement); nice -10 where SCHED_FIFO is refused. Here up to 8
# compilers share the 2 cores, which at normal priority starve the loop for 50-100 ms at a time: the controller's
# stale-input checks and the plant's command watchdog then fire, faults of the machine's load, not of the link.
PRIO_ROBOT="chrt -f 20" PRIO_LOG="chrt -f 10"
chrt -f 20 true 2>/dev/null || PRIO_ROBOT="nice -n -10" PRIO_LOG="nice -n -10"
record() { on "$1" $PRIO_LOG cocarry-logger record --out "$2" --url "$URL" --allow-network >>"$W/loggers.txt" 2>&1; }
record robot "$W/robot.lcmlog"
robot_logger=$last
record workstation "$W/ws.lcmlog"
ws_logger=$last
sleep 0.5

[[ $CASE == model_while_down ]] && { kill -USR1 "$COCARRY_LINKEM_PID"; T_DOWN=$(now_us); }

# --- the robot host
ARGS="--lcm-url '$URL' --allow-network"
# The plant's wall-clock loop runs at RT_FACTOR x 1 kHz (--realtime-factor; default 1 = real time, 1 kHz). With the
# real-time priorities below, 1 kHz held at load 23 on this 2-core VM; without them (nice -10 only) a loaded machine
# does not schedule a 1 kHz loop of three processes on time whatever the link does (350 Hz measured at load 15):
# COCARRY_TWOHOST_RT_FACTOR=0.25 then runs the same checks at 250 Hz, a quarter of the CPU.
RT_FACTOR=${COCARRY_TWOHOST_RT_FACTOR:-1}
RT="--realtime-factor $RT_FACTOR"
# The controller's stale-input limits (20 ms by receipt = 20 ticks at 1 kHz) and the plant's command watchdog (50 ms =
# 50 ticks) are kept at the same number of ticks of this loop.
STALE=$(awk -v f="$RT_FACTOR" 'BEGIN { s = 0.02 / f; printf "--stale-state-s %g --stale-wrench-s %g", s, s }')
RT="$RT --watchdog-s $(awk -v f="$RT_FACTOR" 'BEGIN { printf "%g", 0.05 / f }')"
if [[ $reproduce -eq 1 ]]; then
  PLANT="cocarry-plant --clock realtime $RT --scenario $RUN/scenario.yaml --people follow --payload 3 --script-start-s 0 --script-seed 100 $ARGS"
  CTL="cocarry-controller --mode reproduce --wait-for-models --kn 0.7 $STALE $ARGS"
else
  PLANT="cocarry-plant --clock realtime $RT $ARGS"
  CTL="cocarry-controller --mode admittance $STALE $ARGS"
fi
on robot $PRIO_ROBOT cocarry-launch --url "$URL" --allow-network \
  --proc "cocarry-controller=$CTL" --proc "cocarry-observer=cocarry-observer $ARGS" --proc "cocarry-plant=$PLANT" \
  >"$W/robot_launch.txt" 2>&1
robot_launch=$last
# --- the workstation: the learner shipping the models
start_learner() {
  on workstation cocarry-learner --models "$MODELS" --publish --republish-s 0.5 --lcm-url "$URL" --allow-network \
    >>"$W/learner.txt" 2>&1
  learner=$last
}
[[ $reproduce -eq 1 ]] && start_learner
wait_for "$W/robot_launch.txt" "'cocarry-plant' is up" 30
T_START=$(now_us)
echo "robot host up"

case $CASE in
  loss_1pct | loss_10pct | delay_20ms) sleep 10 ;;
  link_down)
    sleep 4
    T_DOWN=$(now_us); kill -USR1 "$COCARRY_LINKEM_PID"; T_DOWN2=$(now_us)
    sleep 5
    T_UP=$(now_us); kill -USR2 "$COCARRY_LINKEM_PID"; T_UP2=$(now_us)
    sleep 4
    ;;
  model_while_down)
    sleep 3
    T_UP=$(now_us); kill -USR2 "$COCARRY_LINKEM_PID"
    sleep 3
    ;;
  workstation_restart)
    sleep 3
    T_KILL=$(now_us)
    kill -KILL "$learner" "$ws_logger"
    wait "$learner" "$ws_logger" 2>/dev/null
    sleep 2
    T_RESTART=$(now_us)
    record workstation "$W/ws2.lcmlog"
    ws_logger=$last
    start_learner
    sleep 4
    ;;
esac
T_END=$(now_us)
alive=1
kill -0 "$robot_launch" 2>/dev/null || alive=0
[[ $reproduce -eq 1 ]] && stop_pid "$learner"
stop_pid "$robot_launch" 15
wait "$robot_launch"
launch_rc=$?
stop_pid "$ws_logger" 30
stop_pid "$robot_logger" 30
echo "--- robot launcher:"; cat "$W/robot_launch.txt"; echo "--- loggers:"; cat "$W/loggers.txt"
[[ $alive -eq 1 ]] || fail "the robot's launcher ended before the test stopped it (a robot process died)"

export RT_FACTOR CASE W LINK T_START T_END T_DOWN=${T_DOWN:-0} T_DOWN2=${T_DOWN2:-0} T_UP=${T_UP:-0} T_UP2=${T_UP2:-0} \
  T_KILL=${T_KILL:-0} T_RESTART=${T_RESTART:-0}
/usr/bin/python3 "$HERE/check_faults.py" || fail "checks failed (above)"
echo PASS
