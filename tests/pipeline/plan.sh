#!/usr/bin/env bash
# pipeline.plan: cocarry-run --plan-only (which start each payload's demonstrations and reproductions begin from, and
# why; nothing recorded, no run folder made), and --prepare-load auto, the default: a payload at which the partner
# suite lets go is judged by the whole load (were the partner to let go, docs/partner.md "A robot ready for the whole
# load"), every other by the robot's share; --reuse-demos keeps the start the kept demonstrations were recorded from
# (logs/<m>kg/start.txt).
#   plan.sh SOURCE_DIR
set -uo pipefail
SRC=${1:?usage: plan.sh SOURCE_DIR}
fail() { echo "FAIL: $*" >&2; exit 1; }
WORK=$(mktemp -d /tmp/cocarry-plan.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
plan() {  # NAME ARGS...: cocarry-run --plan-only, output in $WORK/NAME.txt, exit status in $rc
  local name=$1
  shift
  echo "--- cocarry-run --plan-only $*"
  cocarry-run --plan-only "$@" >"$WORK/$name.txt" 2>&1
  rc=$?
  cat "$WORK/$name.txt"
  [[ -e "$WORK/out" ]] && fail "$name: --plan-only made the run folder"
  return 0
}
expect() {  # NAME PATTERN: exit 0 and PATTERN (grep -E) in the output
  [[ $rc -eq 0 ]] || fail "$1: exit $rc"
  grep -Eq "$2" "$WORK/$1.txt" || fail "$1: no line matching '$2'"
}
SCRATCH="starts from the scenario's start configuration"
OPTIMUM="starts from the null-space optimum"
# The default scenario's start holds all of 1 kg (0.78 of joint 2's limit): the main job's suite payload is unchanged.
plan one --out "$WORK/out" --payloads 1 --partner default
expect one "payload 1 kg: $SCRATCH; judged by the whole load; partner suite"
# 2 kg: its share at 0.778, all of it at 0.971 of joint 2's limit (>= --prepare-torque-ratio 0.9).
plan two --out "$WORK/out" --payloads 2 --partner default
expect two "payload 2 kg: $OPTIMUM \(payload 2 kg: holding all of it \(--prepare-load auto: the partner suite lets go at 2 kg\)"
expect two "partner case release_lift"
plan two_alone --out "$WORK/out" --payloads 2
expect two_alone "payload 2 kg: $SCRATCH; judged by its share$"
plan two_share --out "$WORK/out" --payloads 2 --partner default --prepare-load share
expect two_share "payload 2 kg: $SCRATCH; judged by its share; partner suite"
# A suite in which nobody lets go: the share.
printf 'cases:\n  - name: stop\n    partner: {kind: stop, stage: carry, at_s: 5, duration_s: 2}\n' >"$WORK/stop.yaml"
plan two_stop --out "$WORK/out" --payloads 2 --partner "$WORK/stop.yaml"
expect two_stop "payload 2 kg: $SCRATCH; judged by its share; partner suite"
# Only the suite's payloads: 1 kg is not one of them.
printf 'payloads_kg: [2]\ncases:\n  - name: rel\n    partner: {kind: release, stage: carry, at_s: 5, regrasp_after_s: 3}\n' \
  >"$WORK/rel2.yaml"
plan both --out "$WORK/out" --payloads 1,2 --partner "$WORK/rel2.yaml"
expect both "payload 1 kg: $SCRATCH; judged by its share$"
expect both "payload 2 kg: $OPTIMUM .*partner suite lets go at 2 kg"
# --reuse-demos: the kept demonstrations' start, whatever the suite asks for now.
mkdir -p "$WORK/kept/logs/2kg"
cp "$SRC/config/scenario_default.yaml" "$WORK/kept/scenario.yaml"
echo scenario >"$WORK/kept/logs/2kg/start.txt"
plan kept_scratch --out "$WORK/kept" --reuse-demos --payloads 2 --partner default
expect kept_scratch "payload 2 kg: $SCRATCH; as its kept demonstrations"
echo prepared >"$WORK/kept/logs/2kg/start.txt"
plan kept_optimum --out "$WORK/kept" --reuse-demos --payloads 2
expect kept_optimum "payload 2 kg: $OPTIMUM \(payload 2 kg: its kept demonstrations were recorded from the null-space optimum"
rm "$WORK/kept/logs/2kg/start.txt"
plan kept_old --out "$WORK/kept" --reuse-demos --payloads 2 --partner default
expect kept_old "payload 2 kg: $SCRATCH; as its kept demonstrations"
echo bogus >"$WORK/kept/logs/2kg/start.txt"
plan kept_bad --out "$WORK/kept" --reuse-demos --payloads 2 --partner default
[[ $rc -eq 1 ]] || fail "kept_bad: exit $rc, expected 1"
grep -q "start.txt: 'bogus' is neither prepared nor scenario" "$WORK/kept_bad.txt" || fail "kept_bad: no clear error"
echo "PASS"
