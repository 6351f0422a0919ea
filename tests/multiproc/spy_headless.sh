#!/usr/bin/env bash
# cocarry-spy under Xvfb, inside a private network namespace, while a publisher sends robot_state_t (and some junk)
# on STATE: the "LCM Spy" window must appear and lcm-spy's stderr must stay free of Java exceptions.
# SPY_SCREENSHOT=FILE.png saves a picture of the display (java ScreenShot.java) to look at by eye.
set -uo pipefail
BIN=${1:?usage: spy_headless.sh BIN_DIR}
HERE=$(dirname "$(readlink -f "$0")")
STARTUP_S=${SPY_STARTUP_S:-15}
SETTLE_S=${SPY_SETTLE_S:-3}
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
# What the test needs is installed by tools/install-deps.sh (xvfb, x11-utils, default-jdk-headless, liblcm-bin): a
# missing one is a failure, not a skip.
for t in Xvfb xwininfo java lcm-spy; do command -v $t >/dev/null || fail "$t not installed (tools/install-deps.sh installs it)"; done
WORK=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT

Xvfb -displayfd 3 -nolisten tcp -screen 0 1280x800x24 3>"$WORK/display" 2>"$WORK/xvfb.err" &
pids+=($!)
for _ in $(seq 100); do [[ -s "$WORK/display" ]] && break; sleep 0.05; done
[[ -s "$WORK/display" ]] || fail "Xvfb did not start: $(cat "$WORK/xvfb.err")"
export DISPLAY=:$(head -1 "$WORK/display")
echo "Xvfb on $DISPLAY"

"$BIN/cocarry-test-publisher" --count 100000 --junk 200 --rate 200 2>/dev/null &
pids+=($!)
"$BIN/cocarry-spy" >"$WORK/spy.out" 2>"$WORK/spy.err" &
spy=$!
pids+=($spy)

up=0
for _ in $(seq $((STARTUP_S * 10))); do
  if xwininfo -root -tree 2>/dev/null | grep -q '"LCM Spy"'; then up=1; break; fi
  kill -0 $spy 2>/dev/null || break
  sleep 0.1
done
sleep "$SETTLE_S"
xwininfo -root -tree | grep -E '"[^"]+"' | sed 's/^ */  window: /' | head -5
if [[ -n "${SPY_SCREENSHOT:-}" ]]; then
  java "$HERE/ScreenShot.java" "$SPY_SCREENSHOT" && echo "screenshot: $SPY_SCREENSHOT"
fi
alive=0
kill -0 $spy 2>/dev/null && alive=1
echo "--- lcm-spy stderr:"; cat "$WORK/spy.err"
echo "--- lcm-spy stdout (head):"; head -20 "$WORK/spy.out"
[[ $up -eq 1 ]] || fail "no 'LCM Spy' window within $STARTUP_S s"
[[ $alive -eq 1 ]] || fail "lcm-spy exited"
grep -Eq "Found [1-9][0-9]* LCM types" "$WORK/spy.out" || fail "lcm-spy found no LCM types on CLASSPATH"
if grep -Eq "Exception|Error:|Unrecognized option" "$WORK/spy.err" "$WORK/spy.out"; then
  fail "lcm-spy printed an exception/error"
fi
echo PASS
