#!/usr/bin/env bash
# faults.bad_urdf_mass (found that common/model did not validate link inertials; fixed in robot_model.cpp):
# a URDF whose link mass is negative, or NaN (urdfdom then drops the link's inertial with only a log line), must make
# every process refuse to start naming the link. Before the fix the plant refused (sim checks the link groups'
# masses) but cocarry-controller and cocarry-observer started with the wrong model (see RELIABILITY.md).
#
#   bad_urdf_mass.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: bad_urdf_mass.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"
URDF=$(dirname "$0")/../../common/urdf/cocarry_wmm.urdf
# The 9th <mass> is half_arm_2_link's (1.1636 kg).
awk 'BEGIN{n=0} /<mass value=/{n++; if(n==9){sub(/<mass value="/,"<mass value=\"-")}} {print}' "$URDF" >"$WORK/negmass.urdf"
awk 'BEGIN{n=0} /<mass value=/{n++; if(n==9){sub(/<mass value="[^"]*"/,"<mass value=\"nan\"")}} {print}' "$URDF" >"$WORK/nanmass.urdf"
printf "plant:\n  urdf: $WORK/negmass.urdf\n" >"$WORK/neg.yaml"
printf "plant:\n  urdf: $WORK/nanmass.urdf\n" >"$WORK/nan.yaml"
expect_refusal "plant: negative mass" "half_arm_2_link" "$BIN/cocarry-plant" --scenario "$WORK/neg.yaml"
expect_refusal "plant: NaN mass" "half_arm_2_link" "$BIN/cocarry-plant" --scenario "$WORK/nan.yaml"
for p in cocarry-controller cocarry-observer; do
  expect_refusal "$p: negative mass" "robot model .*half_arm_2_link.*mass" "$BIN/$p" --urdf "$WORK/negmass.urdf"
  expect_refusal "$p: NaN mass" "robot model .*half_arm_2_link" "$BIN/$p" --urdf "$WORK/nanmass.urdf"
done
echo PASS
