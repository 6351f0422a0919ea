#!/usr/bin/env bash
# faults.saturation: torque saturation and joint limits end in a safe stop with the reason published, and the object
# is not dropped.
#  1. plant (lockstep) with a 3 kg payload attached at the paper's q0 (beyond joint 2's 40 N m at that pose) and the
#     controller in RECONFIGURE mode -> FAULT torque_saturation from cocarry-controller, every command zero from then
#     on, TASK_STATUS faulted, GROUND_TRUTH object_attached true throughout (the grasp is never opened).
#  2. joint 4 past its limit (as the controller's model has it) and the controller in RECONFIGURE mode
#     -> FAULT joint_limit from cocarry-controller naming joint 4, zero commands, safe stop.
#
#   saturation.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: saturation.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"

note "1. 3 kg payload at q0, controller in reconfigure mode"
start plant "$BIN/cocarry-plant" --clock lockstep --payload 3
start observer "$BIN/cocarry-observer"
start controller "$BIN/cocarry-controller" --mode reconfigure
"$BIN/cocarry-fault-probe" --duration-s 5 --expect-fault cocarry-controller:torque_saturation \
  --expect-zero-command --expect-faulted --expect-attached \
  --expect-alive cocarry-plant --expect-alive cocarry-controller >"$WORK/probe1.out" 2>&1
rc=$?
grep -v "^probe:   pid" "$WORK/probe1.out"
[[ $rc -eq 0 ]] || fail "torque saturation checks failed"
alive "$(bgpid plant)" "$(bgpid controller)" || fail "a process died"
for p in controller observer plant; do kill -TERM "$(bgpid $p)"; done
sleep 1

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
