#!/usr/bin/env bash
# cocarry-launch failure handling, in a namespace with a real bus:
#  - a critical process that dies: launcher exits 1 and names the process and its exit status;
#  - a process killed by a signal: named with the signal;
#  - restart: on-failure restarts with back-off, prints it, and gives up after max_restarts;
#  - a process that never publishes HEALTH: timeout error names it;
#  - a bad launch-file key: exit 2, error names the key;
#  - SIGTERM to the launcher: children stopped in reverse order, exit 143.
set -uo pipefail
BIN=${1:?usage: launch_failures.sh BIN_DIR}
L="$BIN/cocarry-launch"
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

expect() {  # expect RC PATTERN -- launcher args...
  local want=$1 pat=$2; shift 3
  "$L" "$@" >"$WORK/out.txt" 2>&1
  local rc=$?
  cat "$WORK/out.txt"
  [[ $rc -eq $want ]] || fail "expected exit $want, got $rc for: $*"
  grep -Eq "$pat" "$WORK/out.txt" || fail "output lacks /$pat/ for: $*"
}

cat >"$WORK/good.yaml" <<YAML
processes:
  - name: counter
    cmd: [$BIN/cocarry-test-counter, --name, counter, --expect, "1000000", --timeout, "30"]
    wait_health: true
    timeout_s: 5
  - name: crasher
    cmd: [sh, -c, "sleep 0.3; exit 3"]
    wait_health: false
YAML
expect 1 "FATAL: critical process 'crasher' ended \(exit status 3\)" -- "$WORK/good.yaml"
grep -q "'counter' is up" "$WORK/out.txt" || fail "counter HEALTH not seen"
grep -q "stopped 'counter'" "$WORK/out.txt" || fail "counter not stopped"

expect 1 "critical process 'k' ended \(killed by signal 9" -- --proc 'k:nowait=sh -c "kill -9 \$\$"'

expect 1 "restarting in 0.10 s \(restart 1 of 2\)" -- \
  --restart-backoff 0.1 --max-restarts 2 --proc 'r:nowait,restart=sh -c "exit 4"'
[[ $(grep -c "restarting in" "$WORK/out.txt") -eq 2 ]] || fail "expected 2 restarts"
grep -q "after 2 restarts: giving up" "$WORK/out.txt" || fail "no give-up message"

expect 1 "'silent' published no HEALTH .* within 0.50 s" -- --health-timeout 0.5 --proc 'silent=sleep 10'

printf 'processes:\n  - name: x\n    cmd: [true]\n    wait_heath: true\n' >"$WORK/bad.yaml"
expect 2 "bad.yaml:2: process #1 \('x'\): unknown key 'wait_heath'" -- "$WORK/bad.yaml"
expect 2 "launch file '.*/missing.yaml' cannot be read" -- "$WORK/missing.yaml"
printf -- '- name: n\n  cmd: [no-such-binary-xyz]\n  wait_health: false\n' >"$WORK/nox.yaml"
expect 1 "process 'n': cannot execute 'no-such-binary-xyz': No such file or directory" -- "$WORK/nox.yaml"

# SIGTERM: both stopped, the later-started first.
"$L" --proc 'a:nowait=sleep 30' --proc 'b:nowait=sleep 30' >"$WORK/out.txt" 2>&1 &
lp=$!
sleep 0.5
kill -TERM $lp
wait $lp
rc=$?
cat "$WORK/out.txt"
[[ $rc -eq 143 ]] || fail "SIGTERM: expected 143, got $rc"
grep "stopped" "$WORK/out.txt" | head -1 | grep -q "'b'" || fail "b (started last) was not stopped first"
echo PASS
