#!/usr/bin/env bash
# twohost.stock_tools: the launch files per host (config/twohost/robot.yaml, workstation.yaml) across the link, each
# started by cocarry-launch on its host; then the stock tools on the workstation see everything the robot publishes:
# lcm-logger (the workstation launch file's) records every channel the robot's own lcm-logger records, and lcm-spy's
# decoder (SpyDecode.java: lcm.spy's type database and the types
# jar, as cocarry-spy) decodes every one of them there. The workstation's launch file also runs cocarry-spy under
# xvfb-run; it must still be running at the end.
#   stock_tools.sh SOURCE_DIR TYPES_JAR RUN_DIR      (RUN_DIR: twohost.pipeline's run, for its models)
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=${1:?usage: stock_tools.sh SOURCE_DIR TYPES_JAR RUN_DIR}
JAR=${2:?}
RUN=${3:?}
if [[ "${4:-}" != --inner ]]; then
  exec cocarry-twohost --delay-ms 2 --jitter-ms 1 -- "$0" "$SRC" "$JAR" "$RUN" --inner
fi
source "$HERE/common.sh"
for t in java xvfb-run lcm-spy lcm-logger; do command -v $t >/dev/null || fail "$t not installed (tools/install-deps.sh)"; done
[[ -f $JAR ]] || fail "types jar $JAR not found (the build makes it)"
[[ -f $RUN/models/3kg/lift.json ]] || fail "no models in $RUN/models/3kg (twohost.pipeline makes them)"
W=$PWD/stock_tools
rm -rf "$W"
mkdir -p "$W"
ln -s "$RUN/models/3kg" "$W/models"
cd "$W"
cleanup() { for p in "${bg_pids[@]}"; do kill -TERM "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT

on robot nice -n -10 lcm-logger --quiet --lcm-url="$LOGGER_URL" -f "$W/robot.lcmlog"
robot_logger=$last
EXPECT=STATE,COMMAND,FT_SENSOR,GROUND_TRUTH,WRENCH_ESTIMATE,TASK_STATUS,HEALTH,GMM_MODEL
CLASSPATH="$JAR:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar" \
  on workstation nice -n 19 java -XX:TieredStopAtLevel=1 -XX:CICompilerCount=1 "$HERE/../multiproc/SpyDecode.java" \
  --lcm-url "$URL" --expect "$EXPECT" >spy.txt 2>spy.err
spy=$last
for _ in $(seq 300); do grep -q "listening" spy.txt 2>/dev/null && break; sleep 0.1; done
grep -q "listening" spy.txt || fail "SpyDecode did not start: $(tail -5 spy.err)"
on workstation cocarry-launch "$SRC/config/twohost/workstation.yaml" --url "$URL" --allow-network >ws_launch.txt 2>&1
ws_launch=$last
wait_for ws_launch.txt "'cocarry-learner' is up" 30
on robot cocarry-launch "$SRC/config/twohost/robot.yaml" --url "$URL" --allow-network >robot_launch.txt 2>&1
robot_launch=$last
wait_for robot_launch.txt "'cocarry-controller' is up" 30
sleep 8
ok=1
for p in $robot_launch $ws_launch; do kill -0 "$p" 2>/dev/null || ok=0; done
spy_alive=0
pgrep -f "lcm[.]spy[.]Spy" >/dev/null && spy_alive=1
stop_pid "$robot_launch" 15
stop_pid "$ws_launch" 40
kill -TERM "$spy"; wait "$spy"; spy_rc=$?
stop_pid "$robot_logger" 30
echo "--- robot launcher:"; cat robot_launch.txt
echo "--- workstation launcher:"; cat ws_launch.txt
echo "--- lcm-spy's decoder on the workstation:"; cat spy.txt
[[ $ok -eq 1 ]] || fail "a launcher ended before the test stopped it"
[[ $spy_rc -eq 0 ]] || fail "a message reached the workstation that lcm-spy's decoder could not decode, or a channel was missing"
[[ $spy_alive -eq 1 ]] || fail "cocarry-spy (lcm-spy under xvfb-run) from workstation.yaml was not running"
HERE=$HERE /usr/bin/python3 - "$W/robot.lcmlog" "$W/workstation.lcmlog" <<'PY' || fail "the workstation's lcm-logger missed something (above)"
import os, sys
sys.path.insert(0, os.environ["HERE"])
import lcmlog
r, w = lcmlog.channel_counts(sys.argv[1]), lcmlog.channel_counts(sys.argv[2])
print(f"{'channel':18s} {'robot':>8s} {'workstation':>12s}")
bad = 0
for ch in sorted(set(r) | set(w)):
    print(f"{ch:18s} {r.get(ch, 0):8d} {w.get(ch, 0):12d}")
# The robot's publishers: every channel its own logger saw must be in the workstation's log. LCM_SELF_TEST is
# liblcm's own udpm route check, sent once by each process that starts liblcm's receive thread: on the robot only its
# lcm-logger does (the cocarry processes read their sockets themselves), before the workstation's logger is up.
for ch, n in r.items():
    if ch not in w and ch != "LCM_SELF_TEST":
        print(f"FAIL: {ch} ({n} on the robot) never reached the workstation's lcm-logger"); bad = 1
rs, ws = lcmlog.states(sys.argv[1]), lcmlog.states(sys.argv[2])
lo, hi = max(rs[0][1], ws[0][1]), min(rs[-1][1], ws[-1][1])
common_r = {s for _, s in rs if lo <= s <= hi}
common_w = {s for _, s in ws if lo <= s <= hi}
# How many each stock logger missed depends on the machine's load (its subscription queue is LCM's default 30
# messages, and it cannot be told otherwise; tests/pipeline/run_reduced.sh): printed, not asserted.
span = hi - lo + 1
print(f"NOTE: STATE seq {lo}..{hi} ({span}): the robot's lcm-logger has {len(common_r)} "
      f"({100 * (1 - len(common_r) / span):.2f} % missed), the workstation's {len(common_w)} "
      f"({100 * (1 - len(common_w) / span):.2f} % missed)")
sys.exit(bad)
PY
echo PASS
