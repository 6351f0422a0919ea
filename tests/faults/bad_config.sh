#!/usr/bin/env bash
# faults.bad_config: bad configuration values make each process refuse to start, with a non-zero exit status and a
# message that names the value: scenario YAML (plant), command-line values, --config files with an unknown key, and
# bad URDF files.
#
#   bad_config.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: bad_config.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"
URDF=$(dirname "$0")/../../common/urdf/cocarry_wmm.urdf

y() { printf "$2" >"$WORK/$1.yaml"; echo "$WORK/$1.yaml"; }
# --- plant: scenario values
expect_refusal "scenario NaN dt" "plant.dt: '.nan' is not a number" "$BIN/cocarry-plant" --scenario "$(y nan 'plant:\n  dt: .nan\n')"
expect_refusal "scenario negative payload mass" "experiment.payloads_kg\[1\]: -3.0+ kg must be in \[0, 8\]" \
  "$BIN/cocarry-plant" --scenario "$(y negmass 'experiment:\n  payloads_kg: [1, -3]\n')"
expect_refusal "scenario unknown key" "unknown key 'plant.dtt'" "$BIN/cocarry-plant" --scenario "$(y unk 'plant:\n  dtt: 0.001\n')"
expect_refusal "scenario negative length" "object.length: -0.6" "$BIN/cocarry-plant" --scenario "$(y len 'object:\n  length: -0.6\n')"
expect_refusal "scenario inf gain" "people.user_stiffness: '.inf' is not a number" \
  "$BIN/cocarry-plant" --scenario "$(y inf 'people:\n  user_stiffness: .inf\n')"
expect_refusal "scenario wrong type" "plant.q_init_deg: expected a list" "$BIN/cocarry-plant" --scenario "$(y typ 'plant:\n  q_init_deg: 5\n')"
expect_refusal "scenario not YAML" "not valid YAML" "$BIN/cocarry-plant" --scenario "$(y notyaml 'plant: [1, 2\n')"
expect_refusal "scenario missing" "cannot open the file" "$BIN/cocarry-plant" --scenario "$WORK/none.yaml"
# --- plant: command line
expect_refusal "plant --payload -1" "--payload must be within 0..8 kg" "$BIN/cocarry-plant" --payload -1
expect_refusal "plant --watchdog-s nan" "--watchdog-s must be positive" "$BIN/cocarry-plant" --watchdog-s nan
expect_refusal "plant --realtime-factor 0" "--realtime-factor must be positive" "$BIN/cocarry-plant" --realtime-factor 0
expect_refusal "plant --clock bogus" "--clock: bogus not in" "$BIN/cocarry-plant" --clock bogus
# --- controller
expect_refusal "controller --kn nan" "k_n must be >= 0, got nan" "$BIN/cocarry-controller" --kn nan
expect_refusal "controller --max-ee-speed -1" "max_ee_speed" "$BIN/cocarry-controller" --max-ee-speed -1
expect_refusal "controller --lambda 100,nan,200" "lambda|Lambda" "$BIN/cocarry-controller" --lambda 100,nan,200
expect_refusal "controller --u 0,0,0" "--u must be a non-zero direction" "$BIN/cocarry-controller" --u 0,0,0
printf 'kn = 0.1\nmax-ee-sped = 0.3\n' >"$WORK/typo.ini"
expect_refusal "controller --config with an unknown key" "not able to parse max-ee-sped" "$BIN/cocarry-controller" --config "$WORK/typo.ini"
printf 'kn = nan\n' >"$WORK/nan.ini"
expect_refusal "controller --config kn = nan" "k_n must be >= 0, got nan" "$BIN/cocarry-controller" --config "$WORK/nan.ini"
# --- observer
expect_refusal "observer --cutoff-hz -5" "cutoff" "$BIN/cocarry-observer" --cutoff-hz -5
printf 'damping = 0.1\ncutof-hz = 3\n' >"$WORK/obs.ini"
expect_refusal "observer --config with an unknown key" "not able to parse cutof-hz" "$BIN/cocarry-observer" --config "$WORK/obs.ini"
# --- URDF: not XML, missing file, a joint without limits (a NaN or negative link mass: bad_urdf_mass.sh)
printf '<robot name="x"><link name="a"/>' >"$WORK/broken.urdf"
sed '0,/<limit lower="-2.24" upper="2.24" effort="40" velocity="1.3963"\/>/s///' "$URDF" >"$WORK/nolimit.urdf"
for p in cocarry-controller cocarry-observer; do
  expect_refusal "$p --urdf not XML" "robot model '.*broken.urdf': not a valid URDF" "$BIN/$p" --urdf "$WORK/broken.urdf"
  expect_refusal "$p --urdf missing" "File does not exist" "$BIN/$p" --urdf "$WORK/none.urdf"
  expect_refusal "$p --urdf joint without limits" "Joint \[joint_2\] is of type REVOLUTE but it does not specify limits" "$BIN/$p" --urdf "$WORK/nolimit.urdf"
done
expect_refusal "plant scenario urdf not XML" "robot model '.*broken.urdf'" "$BIN/cocarry-plant" \
  --scenario "$(y urdf "plant:\n  urdf: $WORK/broken.urdf\n")"
awk 'BEGIN{n=0} /<mass value=/{n++; if(n==9){sub(/<mass value="/,"<mass value=\"-")}} {print}' "$URDF" >"$WORK/negmass.urdf"
expect_refusal "plant scenario urdf negative mass" "half_arm_2_link" "$BIN/cocarry-plant" \
  --scenario "$(y negurdf "plant:\n  urdf: $WORK/negmass.urdf\n")"
# --- learner (if built)
if [[ -x "$BIN/cocarry-learner" ]]; then
  expect_refusal "learner without a mode" "give exactly one of --logs, --live, --models" "$BIN/cocarry-learner"
  expect_refusal "learner --k-lift 0" "k_lift|k-lift|K" "$BIN/cocarry-learner" --logs "$WORK" --k-lift 0
  expect_refusal "learner --bic-range 5" "--bic-range: expected KMIN:KMAX" "$BIN/cocarry-learner" --logs "$WORK" --bic-range 5
fi
echo PASS
