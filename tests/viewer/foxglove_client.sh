#!/usr/bin/env bash
# viewer.foxglove_client: @foxglove/ws-protocol's FoxgloveClient against cocarry-viewer on a running system
# (plant in real time, a demonstration with 1 kg, observer, controller in admittance) while lcm-logger records the
# bus; then the WebSocket's STATE is compared with the bus's and the link frames with the model's FK
# (foxglove_client.js says what and why).
#   foxglove_client.sh BIN_DIR NODE_MODULES
set -uo pipefail
BIN=${1:?usage: foxglove_client.sh BIN_DIR NODE_MODULES}
export NODE_PATH=${2:?node_modules}
HERE=$(cd "$(dirname "$0")" && pwd)
source "$HERE/../faults/lib.sh"
PORT=8765
LINKS=$(grep -c '<link ' "$BIN/../../common/urdf/cocarry_wmm.urdf" 2>/dev/null || grep -c '<link ' "$HERE/../../common/urdf/cocarry_wmm.urdf")

start plant "$BIN/cocarry-plant" --clock realtime --people demo --payload 1 --script-start-s 0.5
start observer "$BIN/cocarry-observer"
start controller "$BIN/cocarry-controller" --mode admittance
start viewer "$BIN/cocarry-viewer" --port $PORT
start logger lcm-logger --quiet -c '^STATE$' -f "$WORK/bus.lcmlog"
sleep 2.5
node "$HERE/foxglove_client.js" --url "ws://127.0.0.1:$PORT" --seconds 3 --out "$WORK" || fail "client failed"
kill -INT "$(bgpid logger)"
for _ in $(seq 1 100); do kill -0 "$(bgpid logger)" 2>/dev/null || break; sleep 0.1; done
"$BIN/cocarry-logger" export --log "$WORK/bus.lcmlog" --channel STATE --csv "$WORK/state.csv" >/dev/null ||
  fail "export of the bus log failed"
node "$HERE/foxglove_client.js" --check "$WORK" --csv "$WORK/state.csv" --model-bin "$BIN/cocarry-model" \
  --links "$LINKS" || fail "checks failed"
kill -0 "$(bgpid viewer)" 2>/dev/null || fail "the viewer died"
echo PASS
