#!/usr/bin/env bash
# viewer.bad_input: cocarry-viewer under bad clients while the control loop runs (plant in real time at 1 kHz,
# observer, controller holding still), with lcm-logger recording STATE to measure the loop's rate per phase.
# Phases (bad_clients.js): malformed WebSocket frames, bad requests, a client that never reads beside one that
# does, 50 clients at once; then a second viewer on the same port; then a fresh client.
# Checks: the viewer never dies and keeps serving (a fresh client gets STATE with p95 latency <= 100 ms); the second
# viewer exits at once with a clear error; the loop's rate during the abuse equals the rate before it: the plant
# publishes at 1 kHz on the wall clock, so every lost or late tick shows as a missing state: the abuse window must
# keep >= 98 % of the baseline's states per second (2 %: the real-time plant's own tick loss, 994-1000 of 1000 per
# second in BENCHMARKS.md, twice over for two windows).
#   bad_input.sh BIN_DIR NODE_MODULES
set -uo pipefail
BIN=${1:?usage: bad_input.sh BIN_DIR NODE_MODULES}
export NODE_PATH=${2:?node_modules}
HERE=$(cd "$(dirname "$0")" && pwd)
source "$HERE/../faults/lib.sh"
PORT=8765
us() { date +%s%6N; }

# The loop runs at a higher priority than the viewer and its clients (nice -10, as root), as a robot's control loop
# would: what is measured is whether the viewer holds the loop up (it must not: it never blocks the bus, and it is
# only a reader), not how the 2 cores are shared (BENCHMARKS.md measures that for the lockstep loop).
prio=()
[[ $EUID -eq 0 ]] && prio=(nice -n -10)
start plant "${prio[@]}" "$BIN/cocarry-plant" --clock realtime
start observer "${prio[@]}" "$BIN/cocarry-observer"
start controller "${prio[@]}" "$BIN/cocarry-controller" --mode idle
start viewer "$BIN/cocarry-viewer" --port $PORT
start logger lcm-logger --quiet -c '^STATE$' -f "$WORK/bus.lcmlog"
sleep 2
t0=$(us)
sleep 6
t1=$(us)
note "abuse"
node "$HERE/bad_clients.js" --port $PORT --phase frames || fail "malformed frames phase"
node "$HERE/bad_clients.js" --port $PORT --phase requests || fail "bad requests phase"
node "$HERE/bad_clients.js" --port $PORT --phase stuck || fail "never-reading client phase"
node "$HERE/bad_clients.js" --port $PORT --phase many || fail "50 clients phase"
t2=$(us)
note "a second viewer on port $PORT"
start=$(us)
timeout 10 "$BIN/cocarry-viewer" --port $PORT >"$WORK/second.out" 2>"$WORK/second.err"
src=$?
el=$((($(us) - start) / 1000))
cat "$WORK/second.err"
[[ $src -ne 0 && $src -ne 124 ]] || fail "the second viewer did not fail (status $src)"
grep -q "cannot serve on http://127.0.0.1:$PORT" "$WORK/second.err" || fail "the second viewer's error is not clear"
echo "second viewer: exit $src after $el ms"
note "a fresh client"
node "$HERE/bad_clients.js" --port $PORT --phase fresh || fail "fresh client phase"
kill -0 "$(bgpid viewer)" 2>/dev/null || fail "the viewer died"
stats=$(curl -s "http://127.0.0.1:$PORT/api/stats")
echo "viewer stats: $stats"
kill -INT "$(bgpid logger)"
for _ in $(seq 1 100); do kill -0 "$(bgpid logger)" 2>/dev/null || break; sleep 0.1; done
"$BIN/cocarry-logger" export --log "$WORK/bus.lcmlog" --channel STATE --csv "$WORK/state.csv" >/dev/null ||
  fail "export failed"
# The plant's ticks per second in the baseline and the abuse windows (by the log's receipt time, column 1): from its
# own seq (column 3, +1 per published state) over its own time (utime, column 2: wall time in real time), so a state
# the logger missed does not count as a lost tick.
read -r base abuse < <(awk -F, -v t0="$t0" -v t1="$t1" -v t2="$t2" 'NR > 1 {
  w = ($1 >= t0 && $1 < t1) ? 1 : ($1 >= t1 && $1 < t2) ? 2 : 0
  if (!w) next
  if (!(w in s0)) { s0[w] = $3; u0[w] = $2 }
  s1[w] = $3; u1[w] = $2 }
  END { printf "%.1f %.1f\n", (s1[1] - s0[1]) / ((u1[1] - u0[1]) / 1e6), (s1[2] - s0[2]) / ((u1[2] - u0[2]) / 1e6) }' \
  "$WORK/state.csv")
echo "loop rate: baseline $base states/s, during the abuse $abuse states/s ($(((t2 - t1) / 1000000)) s)"
awk -v b="$base" -v a="$abuse" 'BEGIN { exit !(b > 900 && a >= 0.98 * b) }' || fail "the loop rate changed"
echo "$stats" | grep -q '"bad_requests":[1-9]' || fail "the viewer counted no bad requests"
echo PASS
