#!/usr/bin/env bash
# twohost.pipeline: the reduced pipeline (tests/pipeline/scenario_short.yaml) across the two-host link
# (cocarry-twohost, 2 +- 1 ms each way). cocarry-run runs on the workstation, where cocarry-logger records the
# demonstrations and the learner trains and then ships the models (GMM_MODEL) over the link; the plant, observer and
# controller run on the robot (--robot-netns); the report is written on the workstation. Every process uses
# udpm ttl=1 with --allow-network. Then the pipeline's own checks (tests/pipeline/check_pipeline.py). Leaves the run
# folder in ./run for the fault tests that reproduce on its models. The recorder is cocarry-logger (lcm-logger's format):
# the stock lcm-logger, whose subscription queue is LCM's default 30 messages, missed 62-70 % of a demonstration's
# states here once the lockstep loop reads its own sockets (11x real time, under SCHED_FIFO beside it), and the
# models learned from what was left missed the lowering force target. lcm-logger and lcm-spy across the link are
# twohost.stock_tools' subject (1 kHz real time, where lcm-logger keeps up).
#   pipeline.sh SCENARIO
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
SCENARIO=${1:?usage: pipeline.sh SCENARIO}
if [[ "${2:-}" != --inner ]]; then
  exec cocarry-twohost --delay-ms 2 --jitter-ms 1 -- "$0" "$SCENARIO" --inner
fi
source "$HERE/common.sh"
rm -rf run run.txt
t0=$(now_us)
# Which programs run on which host, sampled every 0.5 s through the run.
( while :; do
    for h in robot workstation; do
      var=COCARRY_${h^^}_NS
      for p in $(ip netns pids "${!var}" 2>/dev/null); do a=$(tr '\0' '\n' <"/proc/$p/cmdline" 2>/dev/null | head -1); echo "$h ${a##*/}"; done
    done
    sleep 0.5
  done ) >hosts.raw 2>/dev/null &
sampler=$!
# At a real-time priority (SCHED_FIFO 10, inherited by every process it starts; nice -10 where refused): a lockstep
# run is CPU-bound and takes both cores, and on this VM shared with up to 8 compilers it otherwise got a few per cent
# of them (measured at nice -10, load 15-28: 0.12x real time, a demonstration past the 300 s stage bound). The
# kernel's real-time throttling (95 %) leaves the rest of the machine its share.
PRIO="chrt -f 10"
chrt -f 10 true 2>/dev/null || PRIO="nice -n -10"
cocarry-twohost workstation $PRIO cocarry-run --scenario "$SCENARIO" --out run --no-plots --stage-timeout-s 300 \
  --recorder cocarry-logger --lcm-url "$URL" --allow-network --robot-netns "$COCARRY_ROBOT_NS" 2>&1 | tee run.txt
rc=${PIPESTATUS[0]}
echo "wall: $(( ($(now_us) - t0) / 1000000 )) s"
kill "$sampler"
sort -u hosts.raw >hosts.txt
echo "--- programs seen per host:"; cat hosts.txt
for p in cocarry-plant cocarry-observer cocarry-controller; do
  grep -qx "robot $p" hosts.txt || fail "$p never ran on the robot"
  grep -qx "workstation $p" hosts.txt && fail "$p ran on the workstation"
done
for p in cocarry-run cocarry-logger cocarry-learner; do
  grep -qx "workstation $p" hosts.txt || fail "$p never ran on the workstation"
  grep -qx "robot $p" hosts.txt && fail "$p ran on the robot"
done
[[ -f run/report.json ]] || fail "cocarry-run exited $rc and wrote no run/report.json"
# Where each stage ran: the robot's processes in the robot's namespace (the plant's HEALTH pid is in it), the rest on
# the workstation; the models reached the robot only over the link.
grep -q "WARNING: LCM traffic leaves this host (ttl=1)" run.txt || fail "cocarry-run did not use the ttl=1 URL"
grep -E "lcmlog: .* STATE messages missing" run.txt >/dev/null || fail "the learner did not report the logs' sequence gaps"
sed -nE 's/.*lcmlog: [0-9]+ events, ([0-9]+) samples.* ([0-9]+) STATE messages missing.*/\1 \2/p' run.txt |
  awk '{ printf "NOTE: the recorder on the workstation missed %d of %d states (%.3f %%)\n", $2, $1 + $2, 100 * $2 / ($1 + $2) }'
/usr/bin/python3 "$HERE/../pipeline/check_pipeline.py" run || fail "the report's checks failed (see above)"
[[ $rc -eq 0 ]] || fail "cocarry-run exited $rc (3: the report says a target was missed)"
echo PASS
