#!/usr/bin/env bash
# Multi-process test (run inside a private network namespace, see CocarryNetnsTest.cmake):
#  1. cocarry-launch starts cocarry-logger (waits for its HEALTH) then a publisher of N robot_state_t + junk on
#     STATE, --until the publisher: the launcher exits with the publisher's status and stops the logger (SIGINT).
#  2. cocarry-logger export: the CSV has exactly N rows and the junk is counted, not fatal.
#  3. lcm-logplayer replays the log at 10x to a counting subscriber (started first by the launcher, which waits
#     for its HEALTH): it receives exactly N valid states and the junk again as rejections.
set -euo pipefail
BIN=${1:?usage: logger_pipeline.sh BIN_DIR}
N=${N:-200}
JUNK=${JUNK:-5}
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

echo "--- 1. launch logger + publisher"
"$BIN/cocarry-launch" --until pub \
  --proc "cocarry-logger=$BIN/cocarry-logger record --out $WORK/logs/ --channels 'STATE|HEALTH'" \
  --proc "pub:nowait=$BIN/cocarry-test-publisher --count $N --junk $JUNK --rate 2000" 2>&1 | tee "$WORK/launch.txt"
rc=${PIPESTATUS[0]}
[[ $rc -eq 0 ]] || fail "cocarry-launch exited $rc"
grep -q "'cocarry-logger' is up" "$WORK/launch.txt" || fail "launcher did not see the logger's HEALTH"
grep -q "stopped 'cocarry-logger'" "$WORK/launch.txt" || fail "launcher did not stop the logger"
LOG=$(ls "$WORK"/logs/cocarry-*.lcmlog)
[[ $(echo "$LOG" | wc -l) -eq 1 ]] || fail "expected one log file, got: $LOG"
echo "log: $LOG ($(stat -c %s "$LOG") bytes)"

echo "--- 2. export STATE to CSV"
"$BIN/cocarry-logger" export --log "$LOG" --channel STATE --csv "$WORK/state.csv" 2>&1 | tee "$WORK/export.txt"
rows=$(($(wc -l <"$WORK/state.csv") - 1))
[[ $rows -eq $N ]] || fail "CSV has $rows rows, expected $N"
head -1 "$WORK/state.csv" | grep -q '^log_utime_us,utime,seq,last_command_seq,q_0,' || fail "bad CSV header"
head -1 "$WORK/state.csv" | grep -q ',ee_pose_task_6,pivot_encoder_0,pivot_encoder_1,pivot_encoder_valid$' || fail "CSV header does not end with ee_pose_task_6 and the pivot encoder"
grep -q "$JUNK events rejected" "$WORK/export.txt" || fail "export did not report $JUNK rejected events"
# seq column (3rd) must be 0..N-1 in order: nothing lost, nothing reordered.
awk -F, -v n="$N" 'NR>1 { if ($3 != NR-2) { print "seq " $3 " at row " NR-1; bad=1 } } END { exit bad }' \
  "$WORK/state.csv" || fail "seq column not 0..N-1"
# A channel that is not in the log: a clear error naming the channels present.
if "$BIN/cocarry-logger" export --log "$LOG" --channel NOPE_STATE --csv "$WORK/x.csv" 2>"$WORK/err.txt"; then
  fail "export of a missing channel succeeded"
fi
grep -q "channels present: .*STATE" "$WORK/err.txt" || fail "missing-channel error does not list channels"

echo "--- 3. replay with lcm-logplayer to a counting subscriber"
"$BIN/cocarry-launch" --until cocarry-test-counter \
  --proc "cocarry-test-counter=$BIN/cocarry-test-counter --expect $N --expect-rejected $JUNK --timeout 20" \
  --proc "player:nowait,optional=lcm-logplayer -s 10 $LOG" 2>&1 | tee "$WORK/replay.txt"
rc=${PIPESTATUS[0]}
[[ $rc -eq 0 ]] || fail "replay: counter exited $rc"
echo "PASS"
