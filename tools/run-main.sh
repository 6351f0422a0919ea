#!/usr/bin/env bash
# The main job (README): install what is missing, build, then the whole pipeline of the paper's experiment IV-C
# (demonstrations -> learning -> reproduction -> report, then the partner suite) and the force-capability experiment
# IV-B.
# Arguments go to cocarry-run (e.g. --payloads 1 --demos 2). Results: runs/<time>/ (report.md, figures/, logs/).
# --viewer: also serve the live 3D view (cocarry-viewer) on http://127.0.0.1:${COCARRY_VIEWER_PORT:-8765}/ for the
# whole run: both experiments then run in one private namespace, which the viewer joins after opening its port on
# the host (docs/viewer.md); the job then runs at nice COCARRY_VIEWER_JOB_NICE (5), so that the page keeps its frame rate.
# IV-C's payloads run in parallel private namespaces of their own (cocarry-run --jobs, one per core by default).
# The generalisation run (issue 13, docs/goals.md) runs beside IV-C, in a namespace of its own: cocarry-run --goals
# config/goals_main.yaml (the smallest set that measures the issue's figures: 4 demonstrations, 2 test goals with
# references, 1 refused, 1 out of the camera's range) at the goal set's one payload, demonstrations to its goals and a
# reproduction per test goal with cocarry-perception in the loop, into runs/<time>/goals/ (report.md's goals section,
# figures/goals_*.png), on the same transport and recorder as IV-C (after IV-C, on its bus, inside a namespace
# already: --viewer, a test). Its wall time is printed. --goals=FILE runs another goal set (--goals=default:
# config/goals_default.yaml); --no-goals skips it.
# --no-build: use the existing build/bin (a test that already built); --runs-dir DIR: results under DIR/<time>/
# instead of runs/<time>/.
set -euo pipefail
cd "$(dirname "$0")/.."
viewer=0
goals=config/goals_main.yaml
build=1
runs=runs
args=()
want_runs=0
for a in "$@"; do
  if [[ $want_runs -eq 1 ]]; then runs=$a; want_runs=0; continue; fi
  case $a in
    --viewer) viewer=1 ;;
    --no-build) build=0 ;;
    --runs-dir) want_runs=1 ;;
    --runs-dir=*) runs=${a#--runs-dir=} ;;
    --goals) goals=config/goals_main.yaml ;;
    --goals=*) goals=${a#--goals=} ;;
    --no-goals) goals="" ;;
    *) args+=("$a") ;;
  esac
done
# The viewer joins one namespace: the payloads then run there one after another (cocarry-run --jobs 1), not in
# namespaces of their own it could not see.
if [[ $viewer -eq 1 ]]; then
  jobs_given=0
  for a in ${args[@]+"${args[@]}"}; do [[ $a == --jobs* ]] && jobs_given=1; done
  [[ $jobs_given -eq 0 ]] && args+=(--jobs 1)
fi
# The main job's transport and recorder (BENCHMARKS.md, "Session 7"): IV-C's workers run in private namespaces of
# their own, which lcm-spy on the host cannot watch anyway, so they use mpudpm (each process wakes only for the
# channels it subscribes) and cocarry-logger record (lcm-logger's format; it does not drop for a full queue).
# --lcm-url or --recorder among the arguments overrides either; --viewer keeps udpm (the viewer watches the run).
has() { local a; for a in ${args[@]+"${args[@]}"}; do [[ $a == "$1"* ]] && return 0; done; return 1; }
if [[ $viewer -eq 0 ]]; then
  has --lcm-url || args+=(--lcm-url 'mpudpm://239.255.76.67:7668?ttl=0')
  has --recorder || args+=(--recorder cocarry-logger)
fi
[[ $want_runs -eq 0 ]] || { echo "run-main.sh: --runs-dir needs a directory" >&2; exit 2; }
[[ $build -eq 0 ]] || tools/build.sh
stamp=$(date +%Y%m%d-%H%M%S)
# The binaries: this tree's build, or COCARRY_BIN (the tests' build dir).
bin=${COCARRY_BIN:-build/bin}
experiments() {
  local status=0 fc="" gpid="" g0=$SECONDS gp="" a
  # IV-B, and the goals run, beside IV-C (each in a private namespace of its own: the loops are lockstep, so sharing
  # the cores changes their wall time, not their figures), except inside a namespace already (the viewer's, or a
  # test's), where the viewer watches one bus: there they run one after another on it.
  local beside=1
  [[ ${COCARRY_NETNS:-0} == 1 ]] && beside=0
  if [[ $beside -eq 0 ]]; then
    "$bin"/cocarry-experiment force-capability --out "$runs/$stamp/force-capability" || status=$?
  else
    "$bin"/cocarry-experiment force-capability --out "$runs/$stamp/force-capability" > "$runs/$stamp.iv-b.log" 2>&1 &
    fc=$!
  fi
  local goals_run=()
  if [[ -n $goals ]]; then
    # The goal set names its payload (payload_kg); cocarry-run trains that one only.
    gp=$(/usr/bin/python3 -c 'import sys, yaml; f = sys.argv[1]; f = "config/goals_default.yaml" if f == "default" else f; print(yaml.safe_load(open(f)).get("payload_kg", 3))' "$goals")
    # IV-C's transport and recorder (the arguments' --lcm-url / --recorder, else cocarry-run's defaults).
    local transport=() next=""
    for a in "$@"; do
      if [[ -n $next ]]; then transport+=("$next" "$a"); next=""; continue; fi
      case $a in
        --lcm-url | --recorder) next=$a ;;
        --lcm-url=* | --recorder=*) transport+=("$a") ;;
      esac
    done
    goals_run=("$bin"/cocarry-run --out "$runs/$stamp/goals" --goals "$goals" --payloads "$gp" --jobs 1
               ${transport[@]+"${transport[@]}"})
    if [[ $beside -eq 1 ]]; then
      # cocarry-run makes a private namespace of its own when it is not in one (session::ensureNetns).
      "${goals_run[@]}" > "$runs/$stamp.goals.log" 2>&1 &
      gpid=$!
    fi
  fi
  # The default partner suite (config/partner_suite.yaml: its behaviours at the run's first payload) unless the
  # arguments name one.
  local partner=(--partner default)
  for a in "$@"; do [[ $a == --partner* ]] && partner=(); done
  "$bin"/cocarry-run --out "$runs/$stamp/carry" "${partner[@]}" "$@" || { s=$?; [ $status -eq 0 ] && status=$s; }
  echo "run-main: IV-C took $((SECONDS - g0)) s"
  if [[ -n $fc ]]; then
    wait "$fc" || { s=$?; [ $status -eq 0 ] && status=$s; }
    cat "$runs/$stamp.iv-b.log" && rm -f "$runs/$stamp.iv-b.log"
  fi
  if [[ -n $goals ]]; then
    if [[ -n $gpid ]]; then
      wait "$gpid" || { s=$?; [ $status -eq 0 ] && status=$s; }
      cat "$runs/$stamp.goals.log" && rm -f "$runs/$stamp.goals.log"
      echo "run-main: the generalisation run (--goals $goals, beside IV-C) took $((SECONDS - g0)) s from the job's start"
    else
      local g1=$SECONDS
      "${goals_run[@]}" || { s=$?; [ $status -eq 0 ] && status=$s; }
      echo "run-main: the generalisation run (--goals $goals) took $((SECONDS - g1)) s"
    fi
  fi
  return $status
}
mkdir -p "$runs"
t0=$(date +%s.%N)
status=0
if [[ $viewer -eq 1 ]]; then
  port=${COCARRY_VIEWER_PORT:-8765}
  echo "viewer: http://127.0.0.1:$port/ (live for the whole run)"
  # One namespace for both experiments: cocarry-netns execs in place, so the background pid is the namespace's.
  export -f experiments
  export stamp goals runs bin
  # --fresh: a namespace of its own even inside one already (a test's), which the viewer then joins.
  # The job yields the CPU to the viewer and the user's browser (nice COCARRY_VIEWER_JOB_NICE, default 5): a lockstep
  # job takes both cores, and beside it the page drew 19.4 frames/s in one full suite (29.9 in a rerun; the page's
  # bound is 20). Lockstep results do not depend on the job's speed; real-time loops run under SCHED_FIFO, which
  # nice does not touch.
  nice -n "${COCARRY_VIEWER_JOB_NICE:-5}" "$bin"/cocarry-netns --fresh -- bash -c 'experiments "$@"' run-main ${args[@]+"${args[@]}"} &
  inner=$!
  "$bin"/cocarry-viewer --port "$port" --netns "/proc/$inner/ns/net" --netns-wait-s 30 &
  vpid=$!
  wait $inner || status=$?
  if kill -0 $vpid 2>/dev/null; then
    kill -INT $vpid 2>/dev/null || true
    wait $vpid 2>/dev/null || true
  else
    # The page was not updated through the whole run: the job's results stand, but --viewer did not do its part.
    wait $vpid 2>/dev/null || true
    echo "run-main.sh: cocarry-viewer stopped before the job ended (its message is above)" >&2
    [[ $status -ne 0 ]] || status=1
  fi
else
  experiments ${args[@]+"${args[@]}"} || status=$?
fi
echo "results: $runs/$stamp (force-capability/report.md, carry/report.md${goals:+, goals/report.md}; logs/ keeps every run's .lcmlog for cocarry-viewer --log)"
parts="IV-B and IV-C"
[[ -z $goals ]] || parts="IV-B, IV-C and the goals run"
awk -v a="$t0" -v b="$(date +%s.%N)" -v parts="$parts" 'BEGIN { s = b - a; printf "main job wall time (%s, after the build): %d min %.1f s\n", parts, int(s / 60), s - 60 * int(s / 60) }'
exit $status
