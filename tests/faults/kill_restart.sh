#!/usr/bin/env bash
# faults.kill_restart: kill -9 of each process in turn while a task runs; cocarry-launch (restart: on-failure)
# restarts it, and it rejoins.
# The probe's TRACK task moves the flange 10 cm at 0.1 m/s at the start of every 3 s period (t = 3, 6, 9, 12 s, for
# about 1.1 s each), so the kills land while it moves:
#   t=6.4 s kill -9 the controller  -> the plant holds within 50 ms of its last command (drift < 1 cm) and reports
#                                      command_timeout; the restarted controller picks the TRACK task up again and
#                                      resumes from rest (no step in commanded or applied velocity)
#   t=12.4 s kill -9 the plant      -> controller and observer report stale_state; the restarted plant is joined
#                                      (the controller re-seeds from the new plant's state, from rest)
#   t=16 s  task -> ADMITTANCE; t=18 s kill -9 the observer -> the controller reports stale_wrench and commands
#                                      zero; the restarted observer's estimates resume it
# At the end every process is alive (a HEALTH after the end of the watch - 1 s, waited for up to 10 s), each was seen with two pids, every fault raised by a
# survivor was cleared, and the task reached its targets after the restarts.
#
#   kill_restart.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: kill_restart.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"

cat >"$WORK/launch.yaml" <<YAML
processes:
  - name: cocarry-plant
    cmd: [$BIN/cocarry-plant, --clock, realtime]
    restart: on-failure
  - name: cocarry-observer
    cmd: [$BIN/cocarry-observer]
    restart: on-failure
  - name: cocarry-controller
    cmd: [$BIN/cocarry-controller, --mode, idle]
    restart: on-failure
YAML
start probe "$BIN/cocarry-fault-probe" --duration-s 24 --pid-dir "$WORK/pids" \
  --drive-schedule "track@0,admittance@16" --track-offset 0,0.1,0 --track-speed 0.1 --track-period-s 3 \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller \
  --expect-restart cocarry-plant --expect-restart cocarry-observer --expect-restart cocarry-controller \
  --expect-cleared cocarry-plant:command_timeout \
  --expect-cleared cocarry-controller:stale_state --expect-cleared cocarry-observer:stale_state \
  --expect-cleared cocarry-controller:stale_wrench \
  --min-holds 1 --max-hold-latency-ms 60 --max-hold-drift-m 0.01 --check-steps --max-speed "$TRACK_MAX_SPEED" --min-arrivals 3
mark_t0
start launch "$BIN/cocarry-launch" --restart-backoff 0.5 --max-restarts 2 "$WORK/launch.yaml"

ctl=$(pid_from_health cocarry-controller "" 15) || fail "the controller never published HEALTH"
plant=$(pid_from_health cocarry-plant "" 1) || fail "no plant HEALTH"
obs=$(pid_from_health cocarry-observer "" 1) || fail "no observer HEALTH"
at 6.4
note "kill -9 cocarry-controller (pid $ctl)"
kill -9 "$ctl"
ctl2=$(pid_from_health cocarry-controller "$ctl" 10) || fail "the controller was not restarted"
note "controller restarted as pid $ctl2"
at 12.4
note "kill -9 cocarry-plant (pid $plant)"
kill -9 "$plant"
plant2=$(pid_from_health cocarry-plant "$plant" 10) || fail "the plant was not restarted"
note "plant restarted as pid $plant2"
at 18
note "kill -9 cocarry-observer (pid $obs) in admittance mode"
kill -9 "$obs"
obs2=$(pid_from_health cocarry-observer "$obs" 10) || fail "the observer was not restarted"
note "observer restarted as pid $obs2"
wait "$(bgpid probe)"
prc=$?
cat "$WORK/probe.log"
grep -E "restart|ended|killed" "$WORK/launch.log" || true
alive "$(bgpid launch)" || fail "the launcher ended (a process was not restarted?)"
[[ $prc -eq 0 ]] || fail "probe checks failed"
echo PASS
