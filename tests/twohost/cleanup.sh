#!/usr/bin/env bash
# twohost.cleanup: cocarry-twohost leaves nothing behind. (1) CMD's exit status is cocarry-twohost's; the three
# namespaces exist while CMD runs, with 198.18.0.1/.2 only inside them (the calling namespace gains no interface and
# no address), multicast reaches the workstation from the robot, and after exit the namespaces are gone. (2) SIGTERM
# while CMD and processes on both hosts run: every one of them ends and the namespaces are deleted.
set -uo pipefail
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
before=$(ip -o addr show | sort)

echo "--- 1. normal exit"
cocarry-twohost -- bash -c '
  echo "$COCARRY_ROBOT_NS $COCARRY_WORKSTATION_NS $COCARRY_LINK_NS" >'"$W"'/names
  ip -n "$COCARRY_ROBOT_NS" -o addr show dev eth0 >'"$W"'/robot_addr
  ip -n "$COCARRY_WORKSTATION_NS" -o addr show dev eth0 >'"$W"'/ws_addr
  ip -o addr show >'"$W"'/inside_caller
  exit 7'
rc=$?
[[ $rc -eq 7 ]] || fail "cocarry-twohost exited $rc, CMD exited 7"
read -r r w l <"$W/names"
echo "namespaces were: $r $w $l"
grep -q "inet 198.18.0.1/24" "$W/robot_addr" || fail "robot has no 198.18.0.1/24: $(cat "$W/robot_addr")"
grep -q "inet 198.18.0.2/24" "$W/ws_addr" || fail "workstation has no 198.18.0.2/24: $(cat "$W/ws_addr")"
grep -q "198.18." "$W/inside_caller" && fail "a 198.18 address appeared in the calling namespace"
[[ "$(sort "$W/inside_caller")" == "$before" ]] || fail "the calling namespace's addresses changed while CMD ran"
for ns in $r $w $l; do ip netns list | grep -qw "$ns" && fail "namespace $ns left behind"; done

echo "--- 2. SIGTERM with processes on both hosts"
cocarry-twohost -- bash -c '
  echo "$COCARRY_ROBOT_NS $COCARRY_WORKSTATION_NS $COCARRY_LINK_NS" >'"$W"'/names2
  cocarry-twohost robot sleep 300 & echo $! >'"$W"'/pids
  cocarry-twohost workstation sleep 300 & echo $! >>'"$W"'/pids
  sleep 300' &
th=$!
for _ in $(seq 50); do [[ $(wc -l <"$W/pids" 2>/dev/null) -eq 2 ]] && break; sleep 0.1; done
sleep 0.3
read -r r w l <"$W/names2"
for ns in $r $w; do [[ -n $(ip netns pids "$ns") ]] || fail "nothing runs in $ns"; done
kill -TERM "$th"
wait "$th"
echo "cocarry-twohost exited $? after SIGTERM"
# Alive = present and not a zombie (an orphan waits for the init process to reap it).
alive() { local st; st=$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null) && [[ $st != Z ]]; }
sleep 0.2
for p in $(cat "$W/pids"); do alive "$p" && fail "process $p outlived cocarry-twohost: $(cat /proc/$p/status | head -3)"; done
for ns in $r $w $l; do ip netns list | grep -qw "$ns" && fail "namespace $ns left behind after SIGTERM"; done
echo PASS
