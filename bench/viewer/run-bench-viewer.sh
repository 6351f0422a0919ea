#!/usr/bin/env bash
# The viewer's cost on the lockstep loop: plant (lockstep, --duration-s S of sim time) + observer + controller
# (admittance), side by side in one fresh namespace, alternating per round:
#   none    no viewer
#   idle    cocarry-viewer, no client
#   client  cocarry-viewer + one client subscribed to what the page draws (STATE, WRENCH_ESTIMATE, TASK_STATUS,
#           FAULT, HEALTH, GMM_MODEL, /scene) and every /tf/<link> frame
# Real-time factor = S / wall time of the plant (from its start to its exit; includes ~0.2 s of start-up).
#   bench/viewer/run-bench-viewer.sh [BIN_DIR] [ROUNDS] [SIM_S]
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BIN=${1:-$ROOT/build/bin}
ROUNDS=${2:-3}
SIM_S=${3:-20}
if [[ "${COCARRY_NETNS:-}" != 1 ]]; then
  exec "$ROOT/tools/netns/cocarry-netns" --fresh -- "$0" "$BIN" "$ROUNDS" "$SIM_S"
fi
export NODE_PATH=$ROOT/build/processes/viewer/npm/node_modules
PORT=8799
client() {
  node -e '
    const WebSocket = require("ws");
    const ws = new WebSocket("ws://127.0.0.1:" + process.argv[1] + "/", ["foxglove.websocket.v1"]);
    const want = ["STATE", "WRENCH_ESTIMATE", "TASK_STATUS", "FAULT", "HEALTH", "GMM_MODEL", "/scene"];
    let n = 0;
    ws.on("message", (d, bin) => {
      if (bin) { ++n; return; }
      const m = JSON.parse(d);
      if (m.op !== "advertise") return;
      ws.send(JSON.stringify({ op: "subscribe", subscriptions: m.channels
        .filter((c) => want.includes(c.topic) || c.topic.startsWith("/tf/")).map((c, i) => ({ id: i + 1, channelId: c.id })) }));
    });
    process.on("SIGTERM", () => { console.error("client: " + n + " messages"); process.exit(0); });' "$PORT"
}
run() {  # run CONFIG -> prints the real-time factor
  local cfg=$1 vpid="" cpid=""
  if [[ $cfg != none ]]; then
    "$BIN/cocarry-viewer" --port $PORT >/dev/null 2>&1 &
    vpid=$!
    for _ in $(seq 1 100); do curl -sf "http://127.0.0.1:$PORT/api/stats" >/dev/null 2>&1 && break; sleep 0.05; done
  fi
  if [[ $cfg == client ]]; then
    client 2>/tmp/bench-viewer-client.$$ &
    cpid=$!
    sleep 0.5
  fi
  "$BIN/cocarry-observer" >/dev/null 2>&1 &
  local opid=$!
  "$BIN/cocarry-controller" --mode admittance >/dev/null 2>&1 &
  local kpid=$!
  sleep 0.5
  local t0 t1
  t0=$(date +%s%N)
  "$BIN/cocarry-plant" --clock lockstep --duration-s "$SIM_S" >/dev/null 2>&1
  t1=$(date +%s%N)
  kill -INT $opid $kpid 2>/dev/null || true
  wait $opid $kpid 2>/dev/null || true
  [[ -n $cpid ]] && { kill -TERM $cpid; wait $cpid 2>/dev/null || true; }
  [[ -n $vpid ]] && { kill -INT $vpid; wait $vpid 2>/dev/null || true; }
  awk -v s="$SIM_S" -v ns=$((t1 - t0)) 'BEGIN { printf "%.2f", s / (ns / 1e9) }'
}
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
declare -A all
for r in $(seq 1 "$ROUNDS"); do
  line="round $r:"
  for cfg in none idle client; do
    x=$(run $cfg)
    all[$cfg]+="$x "
    line+=" $cfg ${x}x"
  done
  echo "$line"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
for cfg in none idle client; do echo "$cfg: ${all[$cfg]}"; done
