#!/usr/bin/env bash
# Logger throughput: COUNT robot_state_t (433 B) at RATE Hz (0: as fast as the publisher can send).
# RATE > 0: every message must be in the log. RATE 0: losses are allowed (the kernel's receive buffer overflows
# once the burst outruns the logger), but the logger's own drop report must equal the loss exactly.
# Prints the measured numbers.
set -euo pipefail
BIN=${1:?usage: logger_burst.sh BIN_DIR [COUNT] [RATE]}
COUNT=${2:-20000}
RATE=${3:-20000}
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN/cocarry-launch" --until pub \
  --proc "cocarry-logger=$BIN/cocarry-logger record --out $WORK/burst.lcmlog --channels STATE" \
  --proc "pub:nowait=$BIN/cocarry-test-publisher --count $COUNT --junk 0 --rate $RATE" 2>&1 | tee "$WORK/launch.txt"
[[ ${PIPESTATUS[0]} -eq 0 ]] || fail "cocarry-launch failed"
"$BIN/cocarry-logger" export --log "$WORK/burst.lcmlog" --channel STATE --csv "$WORK/s.csv"
rows=$(($(wc -l <"$WORK/s.csv") - 1))
distinct=$(tail -n +2 "$WORK/s.csv" | cut -d, -f3 | sort -u | wc -l)
[[ $distinct -eq $rows ]] || fail "$((rows - distinct)) duplicated seq"
first=$(sed -n 2p "$WORK/s.csv" | cut -d, -f1)
last=$(tail -1 "$WORK/s.csv" | cut -d, -f1)
span_us=$((last - first))
lost=$((COUNT - rows))
drops=$(sed -n "s/.*dropped by the kernel on this logger's sockets (receive buffer full): \([0-9]*\).*/\1/p" \
  "$WORK/launch.txt")
echo "burst at rate $RATE: $rows of $COUNT recorded in a receive span of $((span_us / 1000)) ms" \
     "($(awk -v n="$rows" -v s="$span_us" 'BEGIN { printf "%.0f", (s > 0 ? n / (s * 1e-6) : 0) }') msg/s)," \
     "lost $lost, logger-reported kernel drops ${drops:-?}"
[[ -n "$drops" ]] || fail "logger did not report kernel drops"
[[ $drops -eq $lost ]] || fail "logger reported $drops drops but $lost were lost"
if [[ $RATE -gt 0 ]]; then
  [[ $lost -eq 0 ]] || fail "logger lost $lost of $COUNT at $RATE Hz"
fi
echo "PASS"
