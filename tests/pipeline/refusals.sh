#!/usr/bin/env bash
# Scenarios the robot cannot do end with a clear message and status 1, before any demonstration is recorded
# (inside a private network namespace: the preparing reconfiguration runs on the bus).
#   refusals.sh SOURCE_DIR
set -uo pipefail
SRC=${1:?usage: refusals.sh SOURCE_DIR}
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
expect_refusal() {  # name, expected message (grep -E), cocarry-run arguments...
  local name=$1 msg=$2
  shift 2
  cocarry-run --out "$WORK/$name" --no-plots "$@" >"$WORK/$name.txt" 2>&1
  local rc=$?
  echo "--- $name: exit $rc: $(grep FAILED "$WORK/$name.txt")"
  [[ $rc -eq 1 ]] || { tail -5 "$WORK/$name.txt"; fail "$name: exit $rc, expected 1"; }
  grep -Eq "$msg" "$WORK/$name.txt" || fail "$name: no message matching '$msg'"
  if ls "$WORK/$name"/logs/*/*.lcmlog >/dev/null 2>&1; then fail "$name: demonstrations were recorded"; fi
}
# Beyond the plant's object range: refused before anything runs.
expect_refusal heavy "FAILED: payload 9 kg: the plant takes 0 < m <= 8 kg" --payloads 9
# Out of reach: a 0.9 m lift from q0 (the arm reaches 0.903 m from the shoulder).
sed 's/^  lift_height: 0.16 /  lift_height: 0.9 /' "$SRC/config/scenario_default.yaml" >"$WORK/high.yaml"
expect_refusal high "FAILED: lift height 0.9 m is out of the arm's reach" --scenario "$WORK/high.yaml" --payloads 1
# Beyond every configuration: 8 kg at 15 m/s^2 with no user share needs 130 N m at joint 2 at q0; the reconfiguration
# runs (measured: converged in 40.3 s sim, drift 0.0018 mm) and the optimum still needs 46.2 N m at joint 3.
expect_refusal capability "FAILED: payload 8 kg is beyond the robot's capability.*joint 3.*also after the null-space reconfiguration" \
  --scenario "$SRC/tests/pipeline/scenario_infeasible.yaml"
grep -q "prepared: converged" "$WORK/capability.txt" || fail "capability: the reconfiguration did not run to convergence"
# A reconfiguration the arm cannot follow (its own weight at 20 m/s^2 saturates it) fails instead of starting there.
sed 's/^  gravity: 15.0 /  gravity: 20.0 /' "$SRC/tests/pipeline/scenario_infeasible.yaml" >"$WORK/g20.yaml"
expect_refusal collapse "FAILED: the null-space reconfiguration failed: the flange drifted" --scenario "$WORK/g20.yaml"
echo PASS
