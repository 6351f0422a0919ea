#!/usr/bin/env bash
# Multi-process test (inside a private network namespace, see CocarryNetnsTest.cmake), on the run folder the
# pipeline.reduced test leaves (ctest fixture): the demonstration logs that lcm-logger captured
#  1. train again offline (cocarry-learner --logs, as cocarry-run does): the same models, bit for bit;
#  2. replay the logs through LCM's file:// provider into a live cocarry-learner (--live --lcm-url file://...): the
#     same gaps as the logs have and the same models, bit for bit, always compared (the provider cannot drop).
set -euo pipefail
RUN=${1:?usage: replay_learner.sh RUN_DIR [SEED]}
SEED=${2:-100}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
[[ -d "$RUN/logs" ]] || fail "no run folder at $RUN (pipeline.reduced must run first)"
TAG=$(ls "$RUN/logs" | grep 'kg$' | head -1)
LOGS="$RUN/logs/$TAG"
N=$(ls "$LOGS"/*.lcmlog | wc -l)
[[ $N -ge 1 ]] || fail "no demonstration logs in $LOGS"
WORK=$(mktemp -d)
trap '[[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT; echo "work: $WORK"
ARGS="--seed $SEED --k-lift 10 --k-carry 12 --k-lower 10"

echo "--- 1. offline training again from $N logs in $LOGS"
cocarry-learner --logs "$LOGS" --out "$WORK/offline" $ARGS >"$WORK/offline.txt" 2>&1 || { cat "$WORK/offline.txt"; fail "offline training failed"; }
/usr/bin/python3 "$HERE/compare_models.py" "$RUN/models/$TAG" "$WORK/offline" || fail "offline retraining gave other models"

echo "--- 2. the logs through LCM's file:// provider -> live cocarry-learner (--live, its own bus URL)"
# A replay that cannot lose a state: the file provider hands every event of the log to the learner's handlers inside
# its own handle() call (no socket, no subscription queue in between), so the live learner must see exactly what the
# logs hold and train exactly the same models; the comparison always happens. The logs are merged into one (the
# learner's three channels) with a jump of GAP_S in the time stamps between two demonstrations: the provider waits
# there, and that silence (> --live-gap-s 1.5 s, and > the inbox's 0.5 s restarted-sender rule, each demonstration's
# plant numbering its states from 0) ends a live demonstration. Played at SPEED times the recording's pace (the learner's three channels at 1 kHz each: 9000 messages/s at 3x, far below what
# one learner handles), a gap of GAP_S log seconds lasts GAP_S / SPEED = 5 s of wall time. If the learner fell more
# than 5 - 1.5 = 3.5 s behind the replay the gap would shrink below --live-gap-s: it would then merge or drop a
# demonstration and fail (timeout, or other models), never pass silently.
SPEED=3
GAP_S=15
/usr/bin/python3 "$HERE/merge_logs.py" "$WORK/all.lcmlog" --gap-s $GAP_S --channels 'STATE|DEMO_HANDLE_FT|WRENCH_ESTIMATE' \
  "$LOGS"/*.lcmlog || fail "could not merge the logs"
span_s=$(/usr/bin/python3 -c "
import struct,sys
d=open(sys.argv[1],'rb').read(); h=struct.Struct('>IqqII'); p=0; t=[]
while p < len(d):
    s,n,u,c,l=h.unpack_from(d,p); t.append(u); p+=h.size+c+l
print(int((t[-1]-t[0])/1e6)+1)" "$WORK/all.lcmlog")
echo "merged log spans ${span_s} s, played at speed=$SPEED"
cocarry-learner --live --live-demos "$N" --live-gap-s 1.5 --live-timeout-s $((2 * span_s / SPEED + 120)) \
  --lcm-url "file://$WORK/all.lcmlog?speed=$SPEED" --out "$WORK/live" $ARGS >"$WORK/live.txt" 2>&1 ||
  { tail -40 "$WORK/live.txt" >&2; fail "live learner on the file:// replay failed"; }
grep -E "^cocarry-learner: (live|warning|demonstration)" "$WORK/live.txt" || true
live=$(grep -o 'live collection done: [0-9]*' "$WORK/live.txt" | awk '{print $4}')
[[ -n "$live" ]] || fail "the live learner reported no total"
in_logs=$(grep -o '[0-9]* STATE messages missing' "$WORK/offline.txt" | awk '{s += $1} END {print s + 0}')
echo "STATE messages missing: $in_logs in the logs (lcm-logger's), $live in the live collection"
[[ "$live" -eq "$in_logs" ]] || fail "the live learner saw other gaps than the logs hold ($live vs $in_logs): a replay through the file provider loses nothing"
/usr/bin/python3 "$HERE/compare_models.py" "$RUN/models/$TAG" "$WORK/live" || fail "the live learner on the replayed logs gave other models"
echo "PASS"
