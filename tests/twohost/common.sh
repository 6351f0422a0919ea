# Shared by the two-host test scripts (sourced inside a cocarry-twohost network; the build's bin dir on PATH).
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ -n "${COCARRY_ROBOT_NS:-}" ]] || fail "not inside a cocarry-twohost network"
URL=$COCARRY_TWOHOST_URL
# lcm-logger as the pipeline runs it (tools/pipeline/stages.cpp, loggerArgv): a 4 MB socket buffer, nice -10.
LOGGER_URL="$URL&recv_buf_size=4194304"
bg_pids=()
# on HOST CMD...: CMD in the background on that host; its pid is appended to bg_pids and put in $last.
on() {
  local host=$1
  shift
  cocarry-twohost "$host" "$@" &
  last=$!
  bg_pids+=("$last")
}
# Stops one process started with `on` (SIGINT, then SIGTERM after $2 s, default 10) and waits for it.
stop_pid() {
  local p=$1 grace=${2:-10}
  kill -INT "$p" 2>/dev/null || return 0
  for _ in $(seq $((grace * 10))); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  kill -TERM "$p" 2>/dev/null || true
  wait "$p" 2>/dev/null || true
}
# Waits until FILE contains PATTERN (grep -E), at most S seconds.
wait_for() {
  local file=$1 pattern=$2 s=$3
  for _ in $(seq $((s * 10))); do grep -Eq "$pattern" "$file" 2>/dev/null && return 0; sleep 0.1; done
  fail "no '$pattern' in $file within $s s: $(tail -5 "$file")"
}
now_us() { echo $((${EPOCHREALTIME/./})); }
