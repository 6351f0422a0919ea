# Helpers for the fault tests (sourced). Every test runs inside its own cocarry-netns namespace (ctest), starts its
# processes itself, and stops exactly those (by pid) on exit.
set -uo pipefail

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
note() { echo "== $*"; }

[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace (run through ctest or tools/netns/cocarry-netns)"

BIN=${BIN:?BIN must be set before sourcing lib.sh}
WORK=$(mktemp -d /tmp/cocarry-faults.XXXXXX)
mkdir -p "$WORK/pids"
STARTED=()

# Flange speed bound of the TRACK tests (targets 10 cm away at 0.1 m/s): a start from rest peaks at 0.16 m/s (the
# command ramps up at its rate limit while the reference runs at 0.1 m/s; the position feedback, k_x = 50/s, then
# catches up the lag: 0.1599 m/s measured in every TRACK test, kinematically the same in the WholeBodyController unit
# test). Every resume (after a stall, a restart, junk) must look like such a start; 0.2 m/s = twice the task speed
# leaves the dynamics 25 % over the kinematic peak. A command wound up over a backlog of holding states reached
# 0.64 m/s, an earlier resume without re-seeding 0.49 m/s.
TRACK_MAX_SPEED=0.2

# start NAME CMD...: runs CMD in the background, output in $WORK/NAME.log; its pid in $WORK/NAME.bgpid.
start() {
  local name=$1
  shift
  "$@" >"$WORK/$name.log" 2>&1 &
  local pid=$!
  STARTED+=("$pid")
  echo "$pid" >"$WORK/$name.bgpid"
}
bgpid() { cat "$WORK/$1.bgpid"; }

cleanup() {
  local rc=$?
  for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do
    local p=${STARTED[i]}
    kill -CONT "$p" 2>/dev/null
    kill -TERM "$p" 2>/dev/null
  done
  for p in "${STARTED[@]}"; do
    for _ in $(seq 1 30); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
  done
  wait 2>/dev/null
  if [[ $rc -ne 0 || -n "${KEEP_WORK:-}" ]]; then
    echo "--- logs in $WORK (kept) ---"
    for f in "$WORK"/*.log; do
      [[ -f "$f" ]] || continue
      echo "----- $(basename "$f") (last 25 lines)"
      tail -n 25 "$f"
    done
  else
    rm -rf "$WORK"
  fi
  exit $rc
}
trap cleanup EXIT

# pid_from_health NAME [NOT_PID] [TIMEOUT_S]: the pid a process published on HEALTH (written by the probe's
# --pid-dir $WORK/pids), waiting until it exists and differs from NOT_PID.
pid_from_health() {
  local name=$1 not=${2:-} timeout=${3:-10} f="$WORK/pids/$1.pid"
  local end=$((SECONDS + timeout))
  while ((SECONDS <= end)); do
    if [[ -f "$f" ]]; then
      local p
      p=$(cat "$f")
      if [[ -n "$p" && "$p" != "$not" ]] && kill -0 "$p" 2>/dev/null; then
        echo "$p"
        return 0
      fi
    fi
    sleep 0.05
  done
  return 1
}

# expect_refusal LABEL PATTERN CMD...: CMD must exit non-zero within 10 s, and its output must match PATTERN (ERE).
expect_refusal() {
  local label=$1 pat=$2
  shift 2
  local out="$WORK/refusal.out" rc
  timeout 10 "$@" >"$out" 2>&1
  rc=$?
  [[ $rc -ne 0 ]] || { cat "$out"; fail "$label: exit status 0 (accepted): $*"; }
  [[ $rc -ne 124 ]] || { cat "$out"; fail "$label: did not exit within 10 s (started instead of refusing): $*"; }
  grep -Eq -- "$pat" "$out" || { cat "$out"; fail "$label: the message does not match /$pat/: $*"; }
  echo "ok: $label (exit $rc): $(grep -E -m1 -- "$pat" "$out")"
}

# mark_t0: the reference time for at (call right after starting the probe, whose clock starts then too).
mark_t0() { T0_NS=$(date +%s%N); }
# at T: sleeps until T seconds (decimals allowed) after mark_t0; returns at once if that is past.
at() {
  local whole=${1%.*} frac=0
  [[ $1 == *.* ]] && frac=${1#*.}
  local target=$((T0_NS + whole * 1000000000 + 10#${frac}00000000 / 10 ** ${#frac} * 10))
  local left_ms=$(((target - $(date +%s%N)) / 1000000))
  ((left_ms > 0)) && sleep "$((left_ms / 1000)).$(printf '%03d' $((left_ms % 1000)))"
  return 0
}

# at_plant T CLOCK_FILE [WALL_TIMEOUT_S]: waits until the plant time the probe writes to CLOCK_FILE (--clock-file)
# reaches T seconds; fails after WALL_TIMEOUT_S (default 60) of wall time. For schedules that must land at a point
# of the task, which runs on plant time (a lockstep plant runs at whatever speed the loop allows).
at_plant() {
  local t=$1 file=$2 timeout=${3:-60} end
  end=$((SECONDS + timeout))
  while ((SECONDS <= end)); do
    if [[ -f $file ]] && awk -v t="$t" '{ exit !($1 >= t) }' "$file" 2>/dev/null; then return 0; fi
    sleep 0.01
  done
  fail "plant time did not reach $t s within $timeout s of wall time (at $(cat "$file" 2>/dev/null) s)"
}

# alive PID...: all running (and not zombies).
alive() {
  for p in "$@"; do
    kill -0 "$p" 2>/dev/null || return 1
    [[ "$(ps -o stat= -p "$p" 2>/dev/null)" != Z* ]] || return 1
  done
}
