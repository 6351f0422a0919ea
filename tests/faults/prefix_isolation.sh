#!/usr/bin/env bash
# faults.prefix_isolation: two robots on one bus (one namespace), told apart by their channel prefix (WMM1_, WMM2_),
# do not see each other's messages. Robot 1 runs a TRACK task; robot 2 stays idle.
# Checks: robot 1 reaches its targets; robot 2's flange never moves (< 1 mm/s); every channel on the bus carries one
# of the two prefixes (no process forgot it, HEALTH and FAULT included); each process's HEALTH lists only channels of
# its own robot and no undecodable message (the other robot's traffic never reaches its Inboxes).
#
#   prefix_isolation.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: prefix_isolation.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"
for r in WMM1_ WMM2_; do
  start plant$r "$BIN/cocarry-plant" --clock realtime --channel-prefix $r
  start observer$r "$BIN/cocarry-observer" --channel-prefix $r
  start controller$r "$BIN/cocarry-controller" --mode idle --channel-prefix $r
done
# 11 s of each robot's own plant time (the targets switch on it; a real-time plant on a loaded host lags the wall
# clock), capped at 40 s of wall time; 8000 of the 11 000 states at least (the probe may miss some under load).
start probe2 "$BIN/cocarry-fault-probe" --channel-prefix WMM2_ --until-plant-s 11 --duration-s 40 --max-speed 0.001 --min-states 8000 \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller
"$BIN/cocarry-fault-probe" --channel-prefix WMM1_ --until-plant-s 11 --duration-s 40 --drive track --track-offset 0,0.1,0 \
  --track-period-s 3 --min-arrivals 2 --min-states 8000 --census --only-prefixes WMM1_,WMM2_ \
  --expect-alive cocarry-plant --expect-alive cocarry-observer --expect-alive cocarry-controller >"$WORK/probe1.out" 2>&1
rc1=$?
wait "$(bgpid probe2)"
rc2=$?
echo "--- robot 1 (WMM1_, track)"; grep -v "^probe:   pid" "$WORK/probe1.out"
echo "--- robot 2 (WMM2_, idle)"; grep -v "^probe:   pid" "$WORK/probe2.log"
[[ $rc1 -eq 0 ]] || fail "robot 1 checks failed"
[[ $rc2 -eq 0 ]] || fail "robot 2 checks failed"
# HEALTH of each robot's processes: own channels only, nothing rejected.
for f in "$WORK/probe1.out:WMM1_" "$WORK/probe2.log:WMM2_"; do
  file=${f%%:*} pre=${f##*:}
  other=$([[ $pre == WMM1_ ]] && echo WMM2_ || echo WMM1_)
  grep "^probe:   pid" "$file" | grep -q " $other" && fail "a $pre process lists a $other channel"
  grep "^probe:   pid" "$file" | grep -v "rejected_decode=0 " && fail "a $pre process could not decode messages"
  n=$(grep -c "^probe:   pid .* ${pre}" "$file")
  [[ $n -ge 8 ]] || fail "$pre: only $n channel rows on HEALTH"
done
echo PASS
