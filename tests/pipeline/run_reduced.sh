#!/usr/bin/env bash
# pipeline.reduced (inside a private network namespace, see CocarryNetnsTest.cmake): cocarry-run at reduced size
# (tests/pipeline/scenario_short.yaml: one payload, two demonstrations, short carry), with lcm-spy's decoder
# (SpyDecode.java: lcm.spy.LCMTypeDatabase and the types jar, as cocarry-spy) listening on the bus throughout; then
# check_pipeline.py on the run folder (with --csv: every table also as CSV, the same values as its .npy). Leaves
# the run folder in ./run for pipeline.replay_learner.
#   run_reduced.sh SCENARIO TYPES_JAR
set -uo pipefail
SCENARIO=${1:?usage: run_reduced.sh SCENARIO TYPES_JAR}
JAR=${2:?usage: run_reduced.sh SCENARIO TYPES_JAR}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
rm -rf run spy.txt spy.err
# Every channel a run uses (FAULT, CONTROLLER_MODE and SIM_CONTROL carry events that a clean run does not have;
# tests/faults sends them).
EXPECT=STATE,COMMAND,FT_SENSOR,DEMO_HANDLE_FT,GROUND_TRUTH,WRENCH_ESTIMATE,TASK_STATUS,HEALTH,GMM_MODEL
# The decode check is part of the claim: without Java, lcm.jar or the types jar the test fails (tools/install-deps.sh
# installs them; the build makes the jar).
command -v java >/dev/null || fail "java not found (tools/install-deps.sh installs default-jdk-headless)"
[[ -f /usr/share/java/lcm.jar ]] || fail "/usr/share/java/lcm.jar not found (tools/install-deps.sh installs liblcm-java)"
[[ -f /usr/share/java/jchart2d.jar ]] || fail "/usr/share/java/jchart2d.jar not found (libjchart2d-java)"
[[ -f $JAR ]] || fail "types jar $JAR not found (the build makes it)"
CLASSPATH="$JAR:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar" \
  nice -n 19 java -XX:TieredStopAtLevel=1 -XX:CICompilerCount=1 "$HERE/../multiproc/SpyDecode.java" --expect "$EXPECT" >spy.txt 2>spy.err &
spy=$!
for _ in $(seq 300); do grep -q "listening" spy.txt 2>/dev/null && break; sleep 0.1; done
grep -q "listening" spy.txt || fail "SpyDecode did not start: $(tail -5 spy.err)"
# lcm-spy (Java) has no mpudpm, cocarry-run's default bus: a run it watches is on udpm, as README says a user sets it.
cocarry-run --lcm-url 'udpm://239.255.76.67:7667?ttl=0' --recorder lcm-logger --scenario "$SCENARIO" --out run --no-plots --csv --stage-timeout-s 300 --pin-loop auto > >(tee run.txt) 2>&1 &
run_pid=$!
# Each lockstep run's loop on one core (cocarry-run --pin-loop auto, given: the default, shared, pins a run only beside
# another lease; launch::CpuLease): every 0.2 s, the cores the
# plant, observer and controller under this cocarry-run may use (/proc/<pid>/status), one line per sample.
descendants() { local p; for p in $(pgrep -P "$1"); do echo "$p"; descendants "$p"; done; }
: > affinity.txt
while kill -0 "$run_pid" 2>/dev/null; do
  line=""
  for p in $(descendants "$run_pid"); do
    c=$(cat "/proc/$p/comm" 2>/dev/null) || continue
    case $c in cocarry-plant | cocarry-observ* | cocarry-control*) ;; *) continue ;; esac
    a=$(sed -n 's/^Cpus_allowed_list:\s*//p' "/proc/$p/status" 2>/dev/null) || continue
    line+="$c=$a "
  done
  [[ -z $line ]] || echo "$line" >> affinity.txt
  sleep 0.2
done
wait "$run_pid"
rc=$?
kill -TERM "$spy"
wait "$spy"
spy_rc=$?
echo "--- lcm-spy's decoder on the bus during the run:"
cat spy.txt
[[ $spy_rc -eq 0 ]] || fail "a message on the bus was not decodable the way lcm-spy decodes it"
# 0: every stage ran and the report found every target met; 3: a target was missed (the report names it); 1: a stage
# failed. Only 0 passes; check_pipeline.py below prints which target was missed either way.
[[ -f run/report.json ]] || fail "cocarry-run exited $rc and wrote no run/report.json"
# What lcm-logger missed, by STATE's sequence numbers: the learner must count and report it per log. How much is
# lost depends on the machine's load, so it is printed, not asserted (the stock logger keeps LCM's default
# 30-message subscription queue and cannot be told otherwise: measured 0-0.1 % of ~41 500 states per demonstration
# with the run alone, 1.6-5.9 % with another pipeline run beside it; pipeline.cpp gives it nice -10 and 4 MB).
grep -E "lcmlog: .* STATE messages missing" run.txt >/dev/null || fail "the learner did not report the logs' sequence gaps"
sed -nE 's/.*lcmlog: [0-9]+ events, ([0-9]+) samples.* ([0-9]+) STATE messages missing.*/\1 \2/p' run.txt |
  awk '{ printf "NOTE: lcm-logger missed %d of %d states (%.3f %%)\n", $2, $1 + $2, 100 * $2 / ($1 + $2) }'
# Pinned: in every sample each loop process may use one core, the same for the three (a sample taken across a move
# to another core may differ; at most one of them).
samples=$(wc -l < affinity.txt)
[[ $samples -ge 10 ]] || fail "only $samples samples of the loop's cores (affinity.txt)"
awk '{ n++; split("", cores); k = 0; one = 1
       for (i = 1; i <= NF; i++) { split($i, kv, "="); if (kv[2] !~ /^[0-9]+$/) one = 0; if (!(kv[2] in cores)) { cores[kv[2]] = 1; k++ } }
       if (!one) multi++; else if (k > 1) split_n++ }
     END { printf "loop pinned to one core in %d of %d samples (%d split across cores)\n", n - multi - split_n, n, split_n
           exit !(multi == 0 && split_n <= 1) }' affinity.txt || fail "the loop's processes were not each on one core, the same (affinity.txt: $(sort affinity.txt | uniq -c | sort -rn | head -3))"
grep -qE "done: .* s on core [0-9]+ -> " run.txt || fail "cocarry-run did not say which core a demonstration ran on"
/usr/bin/python3 "$HERE/check_pipeline.py" run --csv || fail "the report's checks failed (see above)"
[[ $rc -eq 0 ]] || fail "cocarry-run exited $rc (3: the report says a target was missed)"
echo PASS
