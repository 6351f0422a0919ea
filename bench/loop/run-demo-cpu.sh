#!/usr/bin/env bash
# CPU per lockstep tick of each process of a recorded demonstration loop, as cocarry-run runs one: cocarry-plant
# (--people demo, 1 kg) + cocarry-observer + cocarry-controller --mode admittance + a recorder, in a private
# namespace, each under GNU time (user + system CPU, voluntary + involuntary context switches, all threads).
# Configurations alternate within each round (same minute): compare them round by round.
#   bench/loop/run-demo-cpu.sh BIN_DIR [SIM_S] [ROUNDS]
# Each configuration is "RECORDER URL MONITOR_EVERY [ARGS...]": RECORDER lcm-logger | cocarry-logger | none | the path
# of another cocarry-logger binary (e.g. an older build); ARGS go to cocarry-logger record. After each run with a
# recorder, its log's STATE events are checked against the plant's ticks (one STATE per tick, seq consecutive). An
# ARG written ctl:X goes to cocarry-controller instead (e.g. ctl:--wake-on-every-wrench).
# Override the list with COCARRY_DEMO_CPU_CONFIGS (';'-separated); COCARRY_DEMO_CPU_KEEP=DIR keeps the logs.
set -euo pipefail
BIN=$(cd "${1:?usage: run-demo-cpu.sh BIN_DIR [SIM_S] [ROUNDS]}" && pwd)
SIM=${2:-5}
ROUNDS=${3:-2}
U='udpm://239.255.76.67:7667?ttl=0'
M='mpudpm://239.255.76.67:7668?ttl=0'
CONFIGS=${COCARRY_DEMO_CPU_CONFIGS:-"lcm-logger $U 1;lcm-logger $U 10;cocarry-logger $U 10;lcm-logger $M 1;cocarry-logger $M 10"}
if [[ ${COCARRY_NETNS:-0} != 1 ]]; then
  exec "$(dirname "$0")/../../tools/netns/cocarry-netns" --fresh -- "$0" "$@"
fi
one() {  # RECORDER URL MONITOR_EVERY [ARGS...]
  local rec=$1 url=$2 every=$3 d pids=() t0 t1 recbin
  shift 3
  local args=() ctl_args=() a
  for a in "$@"; do
    if [[ $a == ctl:* ]]; then ctl_args+=("${a#ctl:}"); else args+=("$a"); fi
  done
  d=$(mktemp -d /tmp/cocarry-demo-cpu.XXXXXX)
  export LCM_DEFAULT_URL=$url
  local T=(/usr/bin/time -f "%U %S %w %c" -o)
  case $rec in
    lcm-logger) "${T[@]}" "$d/rec" nice -n -10 lcm-logger --quiet "--lcm-url=$url" -f "$d/log.lcmlog" & pids+=($!) ;;
    none) ;;
    *)
      recbin=$BIN/cocarry-logger
      [[ $rec == cocarry-logger ]] || recbin=$rec
      "${T[@]}" "$d/rec" nice -n -10 "$recbin" record --out "$d/log.lcmlog" --force "${args[@]}" > /dev/null 2> "$d/rec.txt" &
      pids+=($!) ;;
  esac
  "${T[@]}" "$d/ctl" "$BIN/cocarry-controller" --mode admittance --kn 0.7 ${ctl_args[@]+"${ctl_args[@]}"} 2> /dev/null & pids+=($!)
  "${T[@]}" "$d/obs" "$BIN/cocarry-observer" 2> /dev/null & pids+=($!)
  sleep 0.5
  t0=$(date +%s.%N)
  "${T[@]}" "$d/plant" "$BIN/cocarry-plant" --clock lockstep --people demo --payload 1 --script-start-s 0 \
    --duration-s "$SIM" --monitor-every "$every" 2> /dev/null
  t1=$(date +%s.%N)
  # GNU time ignores SIGINT while it waits: the signal goes to its child.
  for p in "${pids[@]}"; do pkill -INT -P "$p" || true; done
  wait
  local check=""
  if [[ -f $d/log.lcmlog ]]; then
    "$BIN/cocarry-logger" export --log "$d/log.lcmlog" --channel STATE --csv "$d/s.csv" 2> /dev/null || true
    check=$(awk -F, -v ticks="$((SIM * 1000))" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "seq") c = i; next }
      { n++; s = $c + 0; if (n == 1 || s < lo) lo = s; if (n == 1 || s > hi) hi = s }
      END { printf "STATE %d of %d ticks, seq gaps %d", n, ticks, (n ? hi - lo + 1 - n : 0) }' "$d/s.csv")
    if [[ -f $d/rec.txt ]]; then
      check+=", $(grep -o 'dropped by the kernel[^:]*: [0-9]*' "$d/rec.txt" | sed 's/.*: /kernel drops /')"
      check+="$(grep -o 'receive buffer at a drain: [0-9.]* %' "$d/rec.txt" | sed 's/.*: /, peak buffer fill /' || true)"
    fi
  fi
  local label=$rec
  [[ $rec != */* ]] || label=$(basename "$(dirname "$(dirname "$(dirname "$rec")")")")/$(basename "$rec")
  awk -v rec="$label${args[*]:+ ${args[*]}}${ctl_args[*]:+ ctl ${ctl_args[*]}}" -v url="${url%%:*}" -v every="$every" -v sim="$SIM" -v w="$(echo "$t1 - $t0" | bc -l)" \
    -v la="$(cut -d' ' -f1-3 /proc/loadavg)" -v d="$d" 'BEGIN {
      printf "%-14s %-6s every %-3s rtf %5.2f |", rec, url, every, sim / w
      n = split("plant ctl obs rec", ps, " "); sum = 0; sw = 0
      for (i = 1; i <= n; i++) {
        f = d "/" ps[i]; if ((getline line < f) <= 0) continue
        while ((getline l2 < f) > 0) line = l2
        split(line, v, " "); us = (v[1] + v[2]) * 1e6 / (sim * 1000); s = (v[3] + v[4]) / (sim * 1000)
        printf " %s %3.0f us (%4.1f sw)", ps[i], us, s; sum += us; sw += s
      }
      printf " | sum %3.0f us/tick, %4.1f switches/tick | load %s\n", sum, sw, la }'
  [[ -z $check ]] || echo "    $check"
  # COCARRY_DEMO_CPU_KEEP=DIR keeps each run's log there (checks of order and counts).
  if [[ -n ${COCARRY_DEMO_CPU_KEEP:-} && -f $d/log.lcmlog ]]; then
    cp "$d/log.lcmlog" "$COCARRY_DEMO_CPU_KEEP/$(echo "$label" | tr '/ ' '__')-${url%%:*}-$(date +%H%M%S).lcmlog"
  fi
  rm -rf "$d"
}
echo "CPU per tick (user + system), context switches per tick; sim ${SIM} s per run (includes start-up: compare runs)"
for ((r = 1; r <= ROUNDS; r++)); do
  IFS=';' read -ra cs <<< "$CONFIGS"
  for c in "${cs[@]}"; do
    read -r rec url every extra <<< "$c"
    # shellcheck disable=SC2086  # ARGS split on spaces
    one "$rec" "$url" "$every" $extra
  done
done
