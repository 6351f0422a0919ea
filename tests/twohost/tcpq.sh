#!/usr/bin/env bash
# twohost.tcpq: the bus over tcpq:// for links where multicast does not work (cocarry-twohost --tcpq: LCM's TCP hub
# on the robot). The robot's plant, observer and controller (1 kHz, admittance) and a recorder on each host, all on
# tcpq://198.18.0.1:7700 with --allow-network: the workstation's recorder gets every STATE the robot's has (TCP: no
# loss; 0.1 % for the recorders' edges). The robot's loop rate is printed, not asserted: with tcpq the hub is on the
# control loop (plant -> hub -> controller, two TCP hops through a Java process for every message), and the 1 kHz
# loop made 474-572 Hz here. Multicast (the default) keeps the loop off any hub.
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
if [[ "${1:-}" != --inner ]]; then exec cocarry-twohost --tcpq --delay-ms 2 --jitter-ms 1 -- "$0" --inner; fi
source "$HERE/common.sh"
[[ $URL == tcpq://* ]] || fail "not a tcpq network: $URL"
W=$PWD/tcpq
rm -rf "$W"; mkdir -p "$W"
cleanup() { for p in "${bg_pids[@]}"; do kill -TERM "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
PRIO_ROBOT="chrt -f 20" PRIO_LOG="chrt -f 10"
chrt -f 20 true 2>/dev/null || PRIO_ROBOT="nice -n -10" PRIO_LOG="nice -n -10"
on robot $PRIO_LOG cocarry-logger record --out "$W/robot.lcmlog" --url "$URL" --allow-network >>"$W/loggers.txt" 2>&1
rl=$last
on workstation $PRIO_LOG cocarry-logger record --out "$W/ws.lcmlog" --url "$URL" --allow-network >>"$W/loggers.txt" 2>&1
wl=$last
sleep 0.5
A="--lcm-url '$URL' --allow-network"
on robot $PRIO_ROBOT cocarry-launch --url "$URL" --allow-network --proc "cocarry-controller=cocarry-controller --mode admittance $A" \
  --proc "cocarry-observer=cocarry-observer $A" --proc "cocarry-plant=cocarry-plant --clock realtime $A" >"$W/launch.txt" 2>&1
la=$last
wait_for "$W/launch.txt" "'cocarry-plant' is up" 30
sleep 6
stop_pid "$la" 15
stop_pid "$wl" 30
stop_pid "$rl" 30
cat "$W/launch.txt" | grep -v WARNING
HERE=$HERE /usr/bin/python3 - "$W" <<'PY' || fail "checks failed (above)"
import os, sys
sys.path.insert(0, os.environ["HERE"])
import lcmlog
W = sys.argv[1]
r, w = lcmlog.states(W + "/robot.lcmlog"), lcmlog.states(W + "/ws.lcmlog")
seqs_r = [s for _, s in r]
rate = (r[-1][1] - r[int(len(r) * 0.1)][1]) / ((r[-1][0] - r[int(len(r) * 0.1)][0]) * 1e-6)
lo, hi = max(min(seqs_r), min(s for _, s in w)), min(max(seqs_r), max(s for _, s in w))
a = {s for s in seqs_r if lo <= s <= hi}
b = {s for _, s in w if lo <= s <= hi}
print(f"robot: loop {rate:.1f} Hz; STATE {lo}..{hi}: robot's recorder {len(a)}, workstation's {len(b)}")
bad = 0
print(f"NOTE: the robot's 1 kHz loop ran at {rate:.0f} Hz through the tcpq hub")
if len(b) < 0.999 * len(a): print("FAIL: the workstation missed states over TCP"); bad = 1
sys.exit(bad)
PY
echo PASS
