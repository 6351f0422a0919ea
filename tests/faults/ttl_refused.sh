#!/usr/bin/env bash
# faults.ttl_refused: every process refuses an LCM URL whose traffic would leave the host unless --allow-network is
# given (bus::resolveUrl): ttl=1 on the command line and in $LCM_DEFAULT_URL, and the spellings that once slipped
# through (a second ttl= argument, a ','-separated argument, the mpudpm:// provider, a remote tcpq:// server).
# With --allow-network a process starts, and warns. (Runs in a private namespace: nothing can leave it anyway.)
#
#   ttl_refused.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: ttl_refused.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"

G='udpm://239.255.76.67:7667'
pat='(ttl=1|TCP server).*traffic would leave this host.*--allow-network'
procs=("cocarry-plant" "cocarry-observer" "cocarry-controller")
[[ -x "$BIN/cocarry-learner" ]] && procs+=("cocarry-learner --live --live-demos 1")
for p in "${procs[@]}"; do
  read -r -a cmd <<<"$p"
  expect_refusal "${cmd[0]} --lcm-url ttl=1" "$pat" "$BIN/${cmd[0]}" "${cmd[@]:1}" --lcm-url "$G?ttl=1"
  LCM_DEFAULT_URL="$G?ttl=1" expect_refusal "${cmd[0]} \$LCM_DEFAULT_URL ttl=1" "$pat" "$BIN/${cmd[0]}" "${cmd[@]:1}"
done
[[ -x "$BIN/cocarry-logger" ]] &&
  expect_refusal "cocarry-logger record --url ttl=1" "$pat" "$BIN/cocarry-logger" record --out "$WORK/x.lcmlog" --url "$G?ttl=1"
[[ -x "$BIN/cocarry-launch" ]] &&
  expect_refusal "cocarry-launch --url ttl=1" "$pat" "$BIN/cocarry-launch" --url "$G?ttl=1" --proc 'x=sleep 1'

# Spellings that must not pass as host-only.
expect_refusal "second ttl argument" "$pat" "$BIN/cocarry-controller" --lcm-url "$G?ttl=0&ttl=1"
expect_refusal "comma-separated ttl" "$pat" "$BIN/cocarry-controller" --lcm-url "$G?recv_buf_size=100000,ttl=1"
expect_refusal "mpudpm provider" "$pat" "$BIN/cocarry-controller" --lcm-url "mpudpm://239.255.76.67:7667?ttl=1"
expect_refusal "ttl not a number" "ttl ' 1' is not a number" "$BIN/cocarry-controller" --lcm-url "$G?ttl= 1"
expect_refusal "remote tcpq server" "$pat" "$BIN/cocarry-controller" --lcm-url "tcpq://10.1.2.3:7700"

# Explicit opt-in: starts and warns.
start allowed "$BIN/cocarry-controller" --lcm-url "$G?ttl=1" --allow-network
sleep 1.5
alive "$(bgpid allowed)" || { cat "$WORK/allowed.log"; fail "--allow-network: the controller did not start"; }
grep -q "WARNING: LCM traffic leaves this host (ttl=1)" "$WORK/allowed.log" || { cat "$WORK/allowed.log"; fail "no warning"; }
echo "ok: --allow-network starts with: $(grep WARNING "$WORK/allowed.log")"
echo PASS
