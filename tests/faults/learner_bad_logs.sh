#!/usr/bin/env bash
# faults.learner_bad_logs: cocarry-learner on damaged and foreign demonstration logs, at the command line.
# Logs are synthetic demonstrations (cocarry-fault-logs: STATE, DEMO_HANDLE_FT, WRENCH_ESTIMATE at 1 kHz), trained
# with --velocity fd. Checks (exit status, and the message names the file and what is wrong):
#   empty file, not an LCM log, a missing file, a log of another robot (WMM2_ channels), a log of another system
#   (unknown channels only), states without a demonstrator        -> refused, exit != 0
#   truncated in the last event, a corrupted sync word in the middle, undecodable STATE messages
#                                                                  -> used: warnings with byte offsets and counts,
#                                                                     training succeeds on the intact data
#   a folder mixing good and bad logs: without --skip-bad refused naming the bad one; with it trained, each bad
#   one named in a warning
#   --models with a damaged model file                             -> refused, naming the file and the field
#
#   learner_bad_logs.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: learner_bad_logs.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"
L="$BIN/cocarry-learner"
G="$BIN/cocarry-fault-logs"
D="$WORK/logs"
mkdir -p "$D" "$WORK/bad"
for i in 1 2 3; do "$G" --out "$D/demo_$i.lcmlog" --seed $i >/dev/null || fail "cannot write logs"; done
"$G" --out "$WORK/bad/other_robot.lcmlog" --seed 7 --prefix WMM2_ >/dev/null
"$G" --out "$WORK/bad/other_system.lcmlog" --seed 8 --only-unknown >/dev/null
"$G" --out "$WORK/bad/no_demonstrator.lcmlog" --seed 9 --no-demo >/dev/null
: >"$WORK/bad/empty.lcmlog"
for i in $(seq 1 500); do printf 'not an lcm log '; done >"$WORK/bad/not_a_log.lcmlog"
"$G" --out "$WORK/truncated.lcmlog" --seed 4 --truncate-at 0.985
"$G" --out "$WORK/corrupted.lcmlog" --seed 5 --corrupt-sync-at 0.5 --garble-every 400

T=(--out "$WORK/out" --velocity fd)
expect_refusal "empty log" "empty.lcmlog: empty file" "$L" --logs "$WORK/bad/empty.lcmlog" "${T[@]}"
expect_refusal "not a log" "not_a_log.lcmlog: not an LCM log" "$L" --logs "$WORK/bad/not_a_log.lcmlog" "${T[@]}"
expect_refusal "missing log" "nope.lcmlog.*(no such file|does not exist|cannot open)" "$L" --logs "$WORK/nope.lcmlog" "${T[@]}"
expect_refusal "log of another robot" "other_robot.lcmlog: no demonstration in it.*WMM2_STATE" \
  "$L" --logs "$WORK/bad/other_robot.lcmlog" "${T[@]}"
expect_refusal "log of another system" "other_system.lcmlog: no demonstration in it" \
  "$L" --logs "$WORK/bad/other_system.lcmlog" "${T[@]}"
expect_refusal "states without a demonstrator" "no_demonstrator.lcmlog: no demonstration in it: no DEMO_HANDLE_FT" \
  "$L" --logs "$WORK/bad/no_demonstrator.lcmlog" "${T[@]}"

note "damaged but usable logs: intact data used"
"$L" --logs "$WORK/truncated.lcmlog" "$WORK/corrupted.lcmlog" "$D/demo_1.lcmlog" "${T[@]}" >"$WORK/damaged.out" 2>&1
rc=$?
cat "$WORK/damaged.out"
[[ $rc -eq 0 ]] || fail "training on damaged-but-usable logs failed (exit $rc)"
grep -Eq "truncated.lcmlog: truncated after [0-9]+ events \(byte offset [0-9]+" "$WORK/damaged.out" || fail "truncation not reported"
grep -Eq "corrupted.lcmlog: corrupted after [0-9]+ events \(byte offset [0-9]+.*resynchronised at byte [0-9]+" \
  "$WORK/damaged.out" || fail "corruption not reported with its offsets"
grep -Eq "corrupted.lcmlog: .*[0-9]+ messages rejected \(last: STATE: type hash mismatch\)" "$WORK/damaged.out" ||
  fail "undecodable STATE messages not counted"
for s in lift carry lower; do [[ -s "$WORK/out/$s.json" ]] || fail "no $s.json written"; done

note "a folder of good and bad logs"
cp "$WORK"/bad/*.lcmlog "$D/"
expect_refusal "mixed folder without --skip-bad" "(empty.lcmlog: empty file|no demonstration in it|not an LCM log)" \
  "$L" --logs "$D" "${T[@]}"
"$L" --logs "$D" --skip-bad "${T[@]}" >"$WORK/skip.out" 2>&1
rc=$?
cat "$WORK/skip.out"
[[ $rc -eq 0 ]] || fail "--skip-bad: training failed (exit $rc)"
for f in other_robot other_system no_demonstrator empty not_a_log; do
  grep -Eq "warning: skipping .*$f.lcmlog" "$WORK/skip.out" || fail "--skip-bad: $f.lcmlog not named in a warning"
done
grep -Eq "trained 3 demonstrations" "$WORK/skip.out" || fail "--skip-bad: not trained on the 3 good logs"

note "--models with a damaged model file"
mkdir -p "$WORK/models"
cp "$WORK/out/"{lift,carry,lower}.json "$WORK/models/"
sed -i 's/"priors"/"pryors"/' "$WORK/models/carry.json"
expect_refusal "damaged model file" "carry.json.*field 'priors': missing" "$L" --models "$WORK/models" --publish-for-s 0.1
echo PASS
