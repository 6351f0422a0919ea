#!/usr/bin/env bash
# faults.junk: junk on every channel at a high rate while a task runs.
# Plant (real-time clock) + observer + controller; the probe drives a TRACK task (the flange goes 10 cm back and
# forth at 0.1 m/s, a new target every 3 s) and watches. After a clean baseline, cocarry-junk floods all 12 channels.
# Checks: no process exits; every process counted rejections on each channel it subscribes to (HEALTH); no fault that
# bad data could cause is raised (non-finite input, bad sim control, model rejected, saturation, joint limit, stale
# wrench; timing faults such as command_timeout can come from CPU starvation on a loaded machine: they are listed,
# and the system must recover from them); the task keeps reaching its targets; the flange speed never exceeds the controller's max_ee_speed
# (0.5 m/s) plus 10 % and no step in commanded or applied velocity.
#
#   junk.sh BIN_DIR [RATE_HZ] [JUNK_S] [CLOCK]
set -uo pipefail
BIN=${1:?usage: junk.sh BIN_DIR [RATE_HZ] [JUNK_S] [CLOCK]}
RATE=${2:-3000}
JUNK_S=${3:-14}
CLOCK=${4:-realtime}
source "$(dirname "$0")/lib.sh"

BASE_S=4
TOTAL_S=$((BASE_S + JUNK_S + 3))
note "plant ($CLOCK) + observer + controller; junk at $RATE msg/s for $JUNK_S s"
start plant "$BIN/cocarry-plant" --clock "$CLOCK"
start observer "$BIN/cocarry-observer"
start controller "$BIN/cocarry-controller" --mode idle
start probe "$BIN/cocarry-fault-probe" --duration-s "$TOTAL_S" --pid-dir "$WORK/pids" \
  --drive track --track-offset 0,0.1,0 --track-speed 0.1 --track-period-s 3 \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller \
  --min-rejected cocarry-plant:COMMAND:200 --min-rejected cocarry-plant:SIM_CONTROL:200 \
  --min-rejected cocarry-observer:STATE:200 \
  --min-rejected cocarry-controller:STATE:200 --min-rejected cocarry-controller:WRENCH_ESTIMATE:200 \
  --min-rejected cocarry-controller:CONTROLLER_MODE:200 --min-rejected cocarry-controller:GMM_MODEL:200 \
  --forbid-fault '*:stale_wrench' --forbid-fault '*:torque_saturation' --forbid-fault '*:joint_limit' \
  --forbid-fault '*:nonfinite' --forbid-fault '*:bad_sim_control' --forbid-fault '*:model_rejected' \
  --forbid-fault '*:bad_input' \
  --max-speed "$TRACK_MAX_SPEED" --check-steps --min-arrivals $(((TOTAL_S - 2) / 3 - 1))
sleep "$BASE_S"
pids=$(bgpid plant)" "$(bgpid observer)" "$(bgpid controller)
alive $pids || fail "a process died before the junk started"
note "junk starts"
"$BIN/cocarry-junk" --rate "$RATE" --duration-s "$JUNK_S" >"$WORK/junk.out" 2>"$WORK/junk.log"
jrc=$?
cat "$WORK/junk.out"
[[ $jrc -eq 0 ]] || fail "cocarry-junk exited $jrc (3: a junk message passed the guarded decode)"
wait "$(bgpid probe)"
prc=$?
cat "$WORK/probe.log"
alive $pids || fail "a process died during the junk (see the logs)"
[[ $prc -eq 0 ]] || fail "probe checks failed"
echo PASS
