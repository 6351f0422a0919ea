#!/usr/bin/env bash
# faults.stall_<clock>: a stalled process (SIGSTOP for 1 s, then SIGCONT) is detected by the same watchdogs as a dead
# one, and the system recovers when it resumes.
# (The TRACK task moves the flange 10 cm at 0.1 m/s at the start of every 3 s period: the stalls land while it moves.)
#   TRACK task:       SIGSTOP controller -> plant: command_timeout (real-time clock) or lockstep_timeout (lockstep);
#                     the plant holds; after SIGCONT the controller resumes from rest (no velocity step)
#                     SIGSTOP plant      -> controller and observer: stale_state
#   ADMITTANCE task:  SIGSTOP observer   -> controller: stale_wrench (zero command)
# Every fault is cleared after SIGCONT; all processes alive at the end; the task reaches its targets.
#
#   stall.sh BIN_DIR CLOCK
set -uo pipefail
BIN=${1:?usage: stall.sh BIN_DIR realtime|lockstep}
CLOCK=${2:?usage: stall.sh BIN_DIR realtime|lockstep}
source "$(dirname "$0")/lib.sh"

# The task's targets switch every 3 s of plant time. A lockstep plant runs at whatever speed the loop allows (about
# 5x real time here, far less on a loaded machine), so no target may fall due in the 11 s of TRACK: there, progress
# is checked as plant time (2 s of states at least) and the step / drift / fault checks.
if [[ $CLOCK == lockstep ]]; then
  plant_fault=cocarry-plant:lockstep_timeout
  arrivals=0
else
  plant_fault=cocarry-plant:command_timeout
  arrivals=2
fi
start plant "$BIN/cocarry-plant" --clock "$CLOCK"
start observer "$BIN/cocarry-observer"
start controller "$BIN/cocarry-controller" --mode idle
start probe "$BIN/cocarry-fault-probe" --duration-s 19 --pid-dir "$WORK/pids" \
  --drive-schedule "track@0,admittance@11" --track-offset 0,0.1,0 --track-speed 0.1 --track-period-s 3 \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller \
  --expect-cleared "$plant_fault" \
  --expect-cleared cocarry-controller:stale_state --expect-cleared cocarry-observer:stale_state \
  --expect-cleared cocarry-controller:stale_wrench \
  --min-holds 1 --max-hold-latency-ms 60 --max-hold-drift-m 0.01 --check-steps --max-speed "$TRACK_MAX_SPEED" --min-arrivals $arrivals --min-states 2000 --log-speed-above "$TRACK_MAX_SPEED"
mark_t0
pid_from_health cocarry-controller "" 10 >/dev/null || fail "the controller never published HEALTH"
stall() {  # stall NAME SECONDS
  note "SIGSTOP $1 for $2 s"
  kill -STOP "$(bgpid "$1")"
  sleep "$2"
  kill -CONT "$(bgpid "$1")"
  note "SIGCONT $1"
}
at 3.4
stall controller 1
at 6.4
stall plant 1
at 13
stall observer 1
wait "$(bgpid probe)"
prc=$?
cat "$WORK/probe.log"
for p in plant observer controller; do alive "$(bgpid $p)" || fail "cocarry-$p died"; done
[[ $prc -eq 0 ]] || fail "probe checks failed"
echo PASS
