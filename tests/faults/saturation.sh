#!/usr/bin/env bash
# faults.saturation: torque saturation and joint limits end in a safe stop with the reason published, and the object
# is not dropped.
#  1. plant (lockstep) with a 3 kg payload attached at the paper's q0 (beyond joint 2's 40 N m at that pose) and the
#     controller in RECONFIGURE mode -> FAULT torque_saturation from cocarry-controller, TASK_STATUS faulted,
#     GROUND_TRUTH object_attached true throughout (the grasp is never opened); with --saturation-descent 0 every
#     command is zero; with --saturation-descent 1 the arm sinks less and slower than that, then holds.
#  2. joint 4 past its limit (as the controller's model has it) and the controller in RECONFIGURE mode
#     -> FAULT joint_limit from cocarry-controller naming joint 4, zero commands, safe stop.
#
#   saturation.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: saturation.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"

# The plant's motors cannot hold 3 kg at q0 (joint 2 saturates on the first state), so no command can keep the arm
# still: a zero command lets it sink until it hangs. The controller's descent (ControllerParams::
# saturation_descent, --saturation-descent 1) folds the load down the gravity-torque gradient until every torque is under 0.9 of its limit,
# then holds. Both run here on the same plant start, so the comparison is like for like: the descent must sink less
# and slower than the zero command, end holding (flange at rest, last commands zero) and never drop the object.
sat_run() {  # sat_run NAME [controller args]: one 3 kg run; the probe's figures in $WORK/probe_NAME.out
  local name=$1
  shift
  start "plant_$name" "$BIN/cocarry-plant" --clock lockstep --payload 3
  start "observer_$name" "$BIN/cocarry-observer"
  start "controller_$name" "$BIN/cocarry-controller" --mode reconfigure "$@"
  "$BIN/cocarry-fault-probe" --duration-s 5 --expect-fault cocarry-controller:torque_saturation \
    --expect-faulted --expect-attached --expect-alive cocarry-plant --expect-alive cocarry-controller \
    ${SAT_EXTRA:-} >"$WORK/probe_$name.out" 2>&1
  local rc=$?
  grep -v "^probe:   pid" "$WORK/probe_$name.out"
  [[ $rc -eq 0 ]] || fail "torque saturation checks failed ($name)"
  alive "$(bgpid "plant_$name")" "$(bgpid "controller_$name")" || fail "a process died ($name)"
  for p in controller observer plant; do kill -TERM "$(bgpid "${p}_$name")"; done
  sleep 1
}
figure() {  # figure NAME max_speed|max|last
  case $2 in
    max_speed) sed -n 's/.*max_speed=\([0-9.]*\) m\/s.*/\1/p' "$WORK/probe_$1.out" ;;
    max) sed -n 's/.*displacement.*max=\([0-9.]*\) mm.*/\1/p' "$WORK/probe_$1.out" ;;
    last) sed -n 's/.*displacement.*last=\([0-9.]*\) mm.*/\1/p' "$WORK/probe_$1.out" ;;
    sink) sed -n 's/.*height: sink=\([0-9.]*\) mm.*/\1/p' "$WORK/probe_$1.out" ;;
    sink_speed) sed -n 's/.*height: sink=.* mm at up to \([0-9.]*\) m\/s.*/\1/p' "$WORK/probe_$1.out" ;;
  esac
}
note "1a. 3 kg payload at q0, controller in reconfigure mode, zero command on saturation (--saturation-descent 0)"
SAT_EXTRA=--expect-zero-command sat_run zero --saturation-descent 0
note "1b. the same with the descent (--saturation-descent 1)"
sat_run descent --saturation-descent 1
zs=$(figure zero max_speed) zm=$(figure zero max) ds=$(figure descent max_speed) dm=$(figure descent max) dl=$(figure descent last)
zh=$(figure zero sink) zv=$(figure zero sink_speed) dh=$(figure descent sink) dv=$(figure descent sink_speed)
echo "saturation: zero command: displacement ${zm} mm, sink ${zh} mm, peak ${zs} m/s (down ${zv} m/s); descent: displacement ${dm} mm (last ${dl} mm), sink ${dh} mm, peak ${ds} m/s (down ${dv} m/s)"
awk -v a="$dh" -v b="$zh" 'BEGIN { exit !(a < b) }' || fail "the descent sank ${dh} mm, not less than the zero command's ${zh} mm"
awk -v a="$dv" -v b="$zv" 'BEGIN { exit !(a < b) }' || fail "the descent fell at ${dv} m/s, not slower than the zero command's ${zv} m/s"
awk -v a="$ds" -v b="$zs" 'BEGIN { exit !(a < b) }' || fail "the descent's peak speed ${ds} m/s is not below the zero command's ${zs} m/s"
# Holding at the end: the last displacement within 1 mm of the largest (no sinking after the descent; 1 mm covers
# the hold's settling under the plant's position hold).
awk -v a="$dm" -v b="$dl" 'BEGIN { exit !(a - b <= 1.0 && b - a <= 1.0) }' || fail "the flange did not hold after the descent (max ${dm} mm, last ${dl} mm)"
grep -q "last_command .*all_zero=1" "$WORK/probe_descent.out" || fail "the descent did not end in a zero command (hold)"

note "2. joint 4 past its limit in the controller's model, controller in reconfigure mode"
# The plant refuses to start outside its joint limits and the controller never drives a joint past one, so the
# controller is given a model whose joint 4 upper limit (2.50 rad) is below where the plant starts it (147 deg =
# 2.566 rad, inside the plant's 2.57 rad): to the controller, joint 4 is past its limit from the first state.
sed 's|<limit lower="-2.57" upper="2.57" effort="40" velocity="1.3963"/>|<limit lower="-2.57" upper="2.50" effort="40" velocity="1.3963"/>|' \
  "$(dirname "$0")/../../common/urdf/cocarry_wmm.urdf" >"$WORK/narrow.urdf"
grep -q 'upper="2.50"' "$WORK/narrow.urdf" || fail "could not narrow joint 4's limit"
start plant2 "$BIN/cocarry-plant" --clock lockstep --deg --q-init 0,0,0,0,0,44,0,147,0,-55,0
start controller2 "$BIN/cocarry-controller" --mode reconfigure --urdf "$WORK/narrow.urdf"
"$BIN/cocarry-fault-probe" --duration-s 4 --expect-fault cocarry-controller:joint_limit \
  --expect-zero-command --expect-faulted --expect-alive cocarry-plant --expect-alive cocarry-controller \
  >"$WORK/probe2.out" 2>&1
rc=$?
grep -v "^probe:   pid" "$WORK/probe2.out"
[[ $rc -eq 0 ]] || fail "joint limit checks failed"
grep -q "joint_limit at joint 4" "$WORK/probe2.out" || fail "the joint_limit fault does not name joint 4"
echo PASS
