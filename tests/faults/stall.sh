#!/usr/bin/env bash
# faults.stall_<clock>: a stalled process (SIGSTOP for 1 s, then SIGCONT) is detected by the same watchdogs as a dead
# one, and the system recovers when it resumes.
# (The TRACK task moves the flange 10 cm at 0.1 m/s at the start of every 3 s period: the stalls land while it moves.)
#   TRACK task:       SIGSTOP controller -> plant: command_timeout (real-time clock) or lockstep_timeout (lockstep);
#                     the plant holds; after SIGCONT the controller resumes from rest (no velocity step)
#                     SIGSTOP plant      -> controller and observer: stale_state
#   ADMITTANCE task:  SIGSTOP observer   -> controller: stale_wrench (zero command)
# Every fault is cleared after SIGCONT; all processes alive at the end; the task reaches its targets (at least 2 of
# the 3 that fall due in TRACK, at plant time 3, 6 and 9 s; the controller's stall at 3.4 s costs the second one its
# margin: resumed from rest at ~4.4 s it needs ~1.2 s for the 10 cm).
# Everything is scheduled on plant time (the probe's --clock-file and --schedule-plant-clock): the task's targets
# switch on plant time, so a stall lands at the same point of the task whether the plant runs in real time or in
# lockstep (about 5x real time here, far less on a loaded machine). The stalls themselves last 1 s of wall time: the
# watchdogs they must trip are wall-clock ones (50 ms command watchdog, 0.25 s lockstep timeout, stale_state).
#
#   stall.sh BIN_DIR CLOCK
set -uo pipefail
BIN=${1:?usage: stall.sh BIN_DIR realtime|lockstep}
CLOCK=${2:?usage: stall.sh BIN_DIR realtime|lockstep}
source "$(dirname "$0")/lib.sh"

if [[ $CLOCK == lockstep ]]; then
  plant_fault=cocarry-plant:lockstep_timeout
else
  plant_fault=cocarry-plant:command_timeout
fi
arrivals=2
start plant "$BIN/cocarry-plant" --clock "$CLOCK"
start observer "$BIN/cocarry-observer"
start controller "$BIN/cocarry-controller" --mode idle
# At least 19 s of plant time, and 2 s of plant time after the last SIGCONT (the script writes the stop file): in
# lockstep the plant keeps stepping while the observer is stopped (the controller answers with zero commands), so
# the observer's 1 s wall-clock stall can cover most of the remaining plant time on a fast machine, and a fixed plant
# end time would end the watch before the recovery it must see. The wall-clock cap (45 s, under ctest's 60) only
# bounds a plant that stopped advancing.
start probe "$BIN/cocarry-fault-probe" --stop-file "$WORK/stop_probe" --duration-s 45 --pid-dir "$WORK/pids" \
  --clock-file "$WORK/plant_clock" --schedule-plant-clock \
  --drive-schedule "track@0,admittance@11" --track-offset 0,0.1,0 --track-speed 0.1 --track-period-s 3 \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller \
  --expect-cleared "$plant_fault" \
  --expect-cleared cocarry-controller:stale_state --expect-cleared cocarry-observer:stale_state \
  --expect-cleared cocarry-controller:stale_wrench \
  --min-holds 1 --max-hold-latency-ms 60 --max-hold-drift-m 0.01 --check-steps --max-speed "$TRACK_MAX_SPEED" --min-arrivals $arrivals --min-states 2000 --log-speed-above "$TRACK_MAX_SPEED"
pid_from_health cocarry-controller "" 10 >/dev/null || fail "the controller never published HEALTH"
stall() {  # stall NAME SECONDS
  note "SIGSTOP $1 for $2 s"
  kill -STOP "$(bgpid "$1")"
  sleep "$2"
  kill -CONT "$(bgpid "$1")"
  note "SIGCONT $1"
}
at_plant 3.4 "$WORK/plant_clock" 40
stall controller 1
at_plant 6.4 "$WORK/plant_clock" 40
stall plant 1
at_plant 13 "$WORK/plant_clock" 40
stall observer 1
resumed=$(cat "$WORK/plant_clock")
at_plant "$(awk -v t="$resumed" 'BEGIN { e = t + 2; if (e < 19) e = 19; print e }')" "$WORK/plant_clock" 40
touch "$WORK/stop_probe"
wait "$(bgpid probe)"
prc=$?
cat "$WORK/probe.log"
for p in plant observer controller; do alive "$(bgpid $p)" || fail "cocarry-$p died"; done
[[ $prc -eq 0 ]] || fail "probe checks failed"
echo PASS
