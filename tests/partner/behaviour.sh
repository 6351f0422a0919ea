#!/usr/bin/env bash
# partner.* (inside a private network namespace, see CocarryNetnsTest.cmake): one reproduction against a partner who
# does BEHAVIOUR (sim partner: block, docs/partner.md), on the models of pipeline.reduced's run (ctest fixture
# pipeline_run), then check_behaviour.py asserts the issue-12 figures on the logged TASK_STATUS / GROUND_TRUTH / FAULT.
#   behaviour.sh BIN_DIR SCENARIO RUN_DIR BEHAVIOUR CLOCK [controller args...]
#   BEHAVIOUR: none | stop | release | impulse | push | lead0.6 | lead1.0 | lead1.5 | release_lift | stop_lower |
#              sequence (impulse, stop, push in the carry) | outside (release_lift, then stop_lower) |
#              outside2 (a stumble in the lift, a push along the box in the lowering) |
#              KIND@STAGE:AT[:X] (any other timing, below)
set -uo pipefail
BIN=${1:?usage: behaviour.sh BIN SCENARIO RUN_DIR BEHAVIOUR CLOCK [controller args]}
SCENARIO=${2:?}
RUN=${3:?}
BEH=${4:?}
CLOCK=${5:?}
shift 5
HERE=$(cd "$(dirname "$0")" && pwd)
source "$HERE/../faults/lib.sh"
trap cleanup EXIT
MODELS=$(ls -d "$RUN"/models/*kg | head -1)
[[ -f "$MODELS/lift.json" ]] || fail "no models in $RUN/models (pipeline.reduced's run folder)"
PAYLOAD=$(basename "$MODELS" | sed 's/kg//')
S="$WORK/scenario.yaml"
# A payload the start configuration cannot hold (5 kg) was trained from the null-space optimum (cocarry-run
# --prepare auto, the default): its run folder has scenario_prepared.yaml, the start the models were learned from.
# Its dump lists the partner block (empty), replaced below.
if [[ -f "$RUN/scenario_prepared.yaml" ]]; then
  awk '/^partner:/{skip=1; next} skip && /^[^ ]/{skip=0} !skip' "$RUN/scenario_prepared.yaml" >"$S"
else
  cp "$SCENARIO" "$S"
fi
# Times count from the stage's start as the partner sees the robot begin it (timing auto: the following user of a
# reproduction; sim/src/people.hpp PartnerBehaviour).
case "$BEH" in
  none) ;;
  stop) printf 'partner:\n  - {kind: stop, stage: carry, at_s: 8, duration_s: 4}\n' >>"$S" ;;
  release) printf 'partner:\n  - {kind: release, stage: carry, at_s: 8, regrasp_after_s: 5}\n' >>"$S" ;;
  impulse) printf 'partner:\n  - {kind: impulse, stage: carry, at_s: 8, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}\n' >>"$S" ;;
  push) printf 'partner:\n  - {kind: push, stage: carry, at_s: 8, duration_s: 3, force_n: 30, direction: [0, 1, 0]}\n' >>"$S" ;;
  # The partner pulling on along the carry (the scenario's carry displacement): the partner leading, not a push.
  push_along)
    dir=$(/usr/bin/python3 -c 'import sys, yaml; s = yaml.safe_load(open(sys.argv[1]))["script"]; print(s["carry_dx"], s["carry_dy"])' "$S")
    printf 'partner:\n  - {kind: push, stage: carry, at_s: 8, duration_s: 3, force_n: 15, direction: [%s, %s, 0]}\n' \
      ${dir% *} ${dir#* } >>"$S" ;;
  # A 30 N push across the box towards the carry's side (the box along +x at the grasp: +-y by the carry's dy): its
  # swing carries the far end ahead, as a lead's does, but nothing pulls along the box: a push, not the partner
  # leading (since session 20; before, named and then cleared 20 ms later by the robot's own stop).
  push_ahead)
    dy=$(/usr/bin/python3 -c 'import sys, yaml; s = yaml.safe_load(open(sys.argv[1]))["script"]; print(1 if s["carry_dy"] > 0 else -1)' "$S")
    printf 'partner:\n  - {kind: push, stage: carry, at_s: 8, duration_s: 3, force_n: 30, direction: [0, %s, 0]}\n' "$dy" >>"$S" ;;
  lead*) printf 'partner:\n  - {kind: lead, stage: carry, at_s: 0, pace: %s}\n' "${BEH#lead}" >>"$S" ;;
  # The same behaviours outside the carry where they make sense (issue 12, section 1): letting go half-way up the
  # 6 s lift (re-grasping 4 s later), stopping for 3 s a third of the way into the 6 s lowering.
  release_lift) printf 'partner:\n  - {kind: release, stage: lift, at_s: 3, regrasp_after_s: 4}\n' >>"$S" ;;
  stop_lower) printf 'partner:\n  - {kind: stop, stage: lower, at_s: 2, duration_s: 3}\n' >>"$S" ;;
  # One run, three behaviours, each detected, reacted to and cleared before the next (the real-time suite's case):
  # the stumble first (named from the force and the swing, whatever the robot's speed), 5 s into the carry; the stop
  # 5 s after it (the stumble's event and resume: ~2 s) at 0.4 of the carry, where the learned minimum-jerk carry
  # moves at 1.73 times its mean speed (0.81 m / 25 s: 0.056 m/s; the stop rule wants >= stop_expect_speed 0.02);
  # the push 7 s after the stop's start (the 3 s stop and the 1.5 s resume ramp). Times from the carry's start as
  # the partner sees the robot begin it (before session 12 they were the script's, and a real-time start that left
  # the robot 1 s behind moved a stop at 6 s to where the robot was too slow for the rule). Since session 13 the
  # release, 3 s after the push ended (its resume ~2 s), re-grasping 5 s later: the real-time suite's release too.
  # The robot's carry is paused while each event lasts, so it is then ~19 s into its 25 s carry.
  sequence)
    printf 'partner:\n' >>"$S"
    printf '  - {kind: impulse, stage: carry, at_s: 5, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}\n' >>"$S"
    printf '  - {kind: stop, stage: carry, at_s: 10, duration_s: 3}\n' >>"$S"
    printf '  - {kind: push, stage: carry, at_s: 17, duration_s: 3, force_n: 30, direction: [0, 1, 0]}\n' >>"$S"
    printf '  - {kind: release, stage: carry, at_s: 23, regrasp_after_s: 5}\n' >>"$S"
    ;;
  # One run, the behaviours outside the carry (release_lift, then stop_lower): the real-time suite's case for them.
  outside)
    printf 'partner:\n' >>"$S"
    printf '  - {kind: release, stage: lift, at_s: 3, regrasp_after_s: 4}\n' >>"$S"
    printf '  - {kind: stop, stage: lower, at_s: 2, duration_s: 3}\n' >>"$S"
    ;;
  # One run, the stumble in the lift (3 s in) and a 20 N push along the box in the lowering (2 s in, for 1 s): the
  # real-time case for the lift's swing rules and the horizontal part of the score outside the carry (session 22).
  outside2)
    printf 'partner:\n' >>"$S"
    printf '  - {kind: impulse, stage: lift, at_s: 3, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}\n' >>"$S"
    printf '  - {kind: push, stage: lower, at_s: 2, duration_s: 1, force_n: 20, direction: [1, 0, 0]}\n' >>"$S"
    ;;
  # Any other timing: KIND@STAGE:AT[:X], X the stop's or push's duration_s or the release's regrasp_after_s (e.g.
  # stop@carry:3:6, stop@lower:0.5:2, release@lift:1:4, push@carry:12:2, impulse@carry:20; a push's force and
  # horizontal direction may follow: push@carry:8:3:30:0,-1; a stumble's duration, force and direction:
  # impulse@lift:2:0.2:80:0,-1). Checked as its kind.
  # pull@carry:AT:DURATION[:FORCE]: push_along at another time, length and force (15 N unless given), checked as it.
  *@*)
    IFS=':' read -r head at x force <<<"${BEH#*@}"
    kind=${BEH%%@*}
    case "$kind" in
      pull)
        dir=$(/usr/bin/python3 -c 'import sys, yaml; s = yaml.safe_load(open(sys.argv[1]))["script"]; print(s["carry_dx"], s["carry_dy"])' "$S")
        printf 'partner:\n  - {kind: push, stage: %s, at_s: %s, duration_s: %s, force_n: %s, direction: [%s, %s, 0]}\n' \
          "$head" "$at" "${x:?$BEH: a duration}" "${force:-15}" ${dir% *} ${dir#* } >>"$S" ;;
      stop | push)
        # push@STAGE:AT:DURATION[:FORCE[:DX,DY]]: 30 N along +y unless given.
        IFS=':' read -r _ _ _ pforce pdir <<<"${BEH#*@}"
        pdir=${pdir:-0,1}
        printf 'partner:\n  - {kind: %s, stage: %s, at_s: %s, duration_s: %s, force_n: %s, direction: [%s, 0]}\n' \
          "$kind" "$head" "$at" "${x:?$BEH: a duration}" "${pforce:-30}" "${pdir/,/, }" >>"$S" ;;
      release) printf 'partner:\n  - {kind: release, stage: %s, at_s: %s, regrasp_after_s: %s}\n' "$head" "$at" \
        "${x:?$BEH: a re-grasp time}" >>"$S" ;;
      impulse)
        # impulse@STAGE:AT[:DURATION[:FORCE[:DX,DY]]]: 60 N for 0.3 s along +y unless given.
        IFS=':' read -r _ _ _ iforce idir <<<"${BEH#*@}"
        idir=${idir:-0,1}
        printf 'partner:\n  - {kind: impulse, stage: %s, at_s: %s, duration_s: %s, force_n: %s, direction: [%s, 0]}\n' \
          "$head" "$at" "${x:-0.3}" "${iforce:-60}" "${idir/,/, }" >>"$S" ;;
      *) fail "unknown behaviour kind $kind in $BEH" ;;
    esac
    ;;
  *) fail "unknown behaviour $BEH" ;;
esac
# The plant runs this long after the script's end: the reproduction ends ~2 s after it (lockstep, pace 1.0), a stop
# lengthens it by its duration and the resume. The leads end 1.7 s (pace 0.6) and 2.0 s (1.5) after it (the carry's
# stage time-out, not the partner, ends a slow carry; measured); the sequence 4.3 s (lockstep) to 9.1 s (real time:
# the stop's probing cycles differ) after it before it had a release (since session 13: 10 s more for the re-grasp);
# a release by the time to the re-grasp (5 s), the far end's return and the resume (3 kg, lockstep: completed 10.1 s
# after the script's end; 16 s leaves 6 s). The run ends 1.5 s after the reproduction's anyway (below).
case "$BEH" in stop | stop_lower) after=20 ;; sequence) after=24 ;; release | release_lift) after=16 ;; outside | outside2) after=24 ;; lead1.5) after=22 ;; *) after=6 ;; esac
# Any other slower lead (pace > 1): as lead1.5 (a lead at 1.3 ran out of plant time 6 s after the script, mid-lowering).
[[ $BEH == lead* && $BEH != lead1.5 ]] && awk -v p="${BEH#lead}" 'BEGIN { exit !(p > 1) }' && after=22
# The generic form: the stop's duration or the time to the re-grasp beyond the fixed cases' (4 s, 5 s), and the push
# and stumble as a stop of their own length (their resume after them).
if [[ $BEH == *@* ]]; then
  case "$kind" in
    stop | push | pull) after=$(awk -v d="$x" 'BEGIN { print int(16 + d + 1) }') ;;
    release) after=$(awk -v d="$x" 'BEGIN { print int(11 + d + 1) }') ;;
    impulse) after=12 ;;
  esac
fi
# The held object's length (the scenario's object.length): the controller's pivot-encoder rules need where the
# partner holds (docs/partner.md, "Pivot encoder").
LENGTH=$(awk '/^object:/{o=1; next} /^[^ #]/{o=0} o && $1=="length:"{print $2; exit}' "$S")
[[ -n "$LENGTH" ]] || fail "no object.length in $S"
LOG="$WORK/run.lcmlog"
# The main job's transport (tools/run-main.sh): on mpudpm each process wakes only for the channels it subscribes,
# about a third less CPU per lockstep tick than udpm (BENCHMARKS.md, "Session 7"); the figures do not depend on it.
export LCM_DEFAULT_URL='mpudpm://239.255.76.67:7668?ttl=0'
# cocarry-logger, not the stock lcm-logger: under the suite's load lcm-logger lost messages (its socket buffer
# overflowed: 182 TASK_STATUS gaps in one run) and the checks judged the behaviour on what it kept
# (check_behaviour.py asserts a lockstep log complete). cocarry-logger reads the sockets in batches with 8 MB
# buffers; the stock tools are pipeline.reduced's and the logger tests'.
start logger nice -n -10 "$BIN/cocarry-logger" record --channels 'TASK_STATUS|GROUND_TRUTH|FAULT|WRENCH_ESTIMATE' \
  --out "$LOG" --force
# Real time: the loop's processes under SCHED_FIFO, as cocarry-run --clock realtime starts them (--rt-priority).
rt=()
[[ $CLOCK == realtime ]] && rt=(--rt-priority 20)
start learner "$BIN/cocarry-learner" --models "$MODELS" --publish --republish-s 0.5
start observer "$BIN/cocarry-observer" "${rt[@]}"
# Without the encoder's rules: --repro-object-length 0 among the controller args (given once: CLI11 refuses a repeat).
length_arg=(--repro-object-length "$LENGTH")
for a in "$@"; do [[ $a == --repro-object-length* ]] && length_arg=(); done
start controller "$BIN/cocarry-controller" --mode reproduce --wait-for-models --kn 0.7 "${length_arg[@]}" "${rt[@]}" "$@"
note "reproduction ($CLOCK) against partner behaviour $BEH, $PAYLOAD kg, controller args: $*"
# The plant runs until the controller reports the reproduction done and DONE_SETTLE_S more (the checks need the done
# stage on TASK_STATUS, nothing after it), or at most until `after` past the script's end: in real time the fixed
# time alone kept each run ~10 s past its end.
timeout 600 "$BIN/cocarry-plant" --scenario "$S" --clock "$CLOCK" --people follow --payload "$PAYLOAD" "${rt[@]}" \
  --script-start-s 0 --script-seed 1 --exit-after-script-s "$after" >"$WORK/plant.log" 2>&1 &
plant_pid=$!
# COCARRY_STALL_OBSERVER=AT_S:STALL_S: the observer stopped (SIGSTOP) for STALL_S, AT_S after the plant's start: a
# stall of the loop over the controller's 20 ms stale-input stop and under the 100 ms stale fault; the controller's
# own stop and restart must not be named a partner's event (RELIABILITY.md "A short loop stall"; a manual check, not
# in ctest: the machine's own stalls add to it in a suite).
if [[ -n ${COCARRY_STALL_OBSERVER:-} ]]; then
  IFS=: read -r stall_at stall_s <<<"$COCARRY_STALL_OBSERVER"
  (
    sleep "$stall_at"
    kill -STOP "$(bgpid observer)" && sleep "$stall_s" && kill -CONT "$(bgpid observer)"
    note "observer stalled ${stall_s} s at ${stall_at} s"
  ) &
fi
DONE_SETTLE_S=${DONE_SETTLE_S:-1.5}
while kill -0 "$plant_pid" 2>/dev/null; do
  if grep -q "reproduction done" "$WORK/controller.log" 2>/dev/null; then
    sleep "$DONE_SETTLE_S"
    kill -INT "$plant_pid" 2>/dev/null
    break
  fi
  sleep 0.2
done
wait "$plant_pid" || fail "plant failed: $(tail -5 "$WORK/plant.log")"
sleep 1
kill -INT "$(bgpid logger)"
for _ in $(seq 100); do kill -0 "$(bgpid logger)" 2>/dev/null || break; sleep 0.1; done
for ch in TASK_STATUS GROUND_TRUTH WRENCH_ESTIMATE; do
  "$BIN/cocarry-logger" export --log "$LOG" --channel "$ch" --csv "$WORK/$ch.csv" >/dev/null || fail "export $ch"
done

grep -h "cocarry-controller" "$WORK/controller.log" | grep -iE "partner|capacity|torque|joint_limit" | head -40
# The checks are by kind (release_lift is a release, stop_lower a stop).
check=$(echo "$BEH" | sed -E 's/_(lift|lower)$//; s/^push_ahead$/push/; s/^pull@.*$/push_along/; s/@.*$//')
/usr/bin/python3 "$HERE/check_behaviour.py" "$WORK" "$check" "$CLOCK" || fail "checks failed for $BEH"
echo PASS
