#!/usr/bin/env bash
# pipeline.partner (inside a private network namespace, see CocarryNetnsTest.cmake): cocarry-run --partner on a copy
# of pipeline.reduced's run folder (--reuse-demos: retrain, the normal reproduction, then one reproduction per case
# of tests/pipeline/partner_suite_short.yaml), then check_partner.py: the report's partner section lists every case
# with its numbers. A bad suite is refused before anything moves.
#   partner.sh SCENARIO RUN_DIR SUITE
set -uo pipefail
SCENARIO=${1:?usage: partner.sh SCENARIO RUN_DIR SUITE}
RUN=${2:?usage: partner.sh SCENARIO RUN_DIR SUITE}
SUITE=${3:?usage: partner.sh SCENARIO RUN_DIR SUITE}
HERE=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
[[ -d "$RUN/logs" ]] || fail "no run folder at $RUN (pipeline.reduced must run first)"
WORK=$(mktemp -d /tmp/cocarry-pipeline-partner.XXXXXX)
trap '[[ -n "${KEEP:-}" ]] || rm -rf "$WORK"' EXIT
echo "work: $WORK"
# pipeline.reduced's run as an earlier run (as options.sh's copy_run): demonstrations, their CSV, the scenario.
mkdir -p "$WORK/run"
cp -a "$RUN/." "$WORK/run/" || fail "could not copy $RUN"
rm -rf "$WORK/run/models" "$WORK/run/report.json" "$WORK/run/report.md" "$WORK/run/run_status.json" \
  "$WORK/run/figures" "$WORK/run"/logs/reproduction_*.lcmlog "$WORK/run"/csv/*/reproduction_*

# A suite naming a payload the run does not train, and one with a bad behaviour: exit 1 with the reason.
printf 'payloads_kg: [5]\ncases:\n  - {name: a, partner: {kind: stop}}\n' >"$WORK/bad_payload.yaml"
printf 'cases:\n  - {name: a, partner: {kind: lead, pace: 3}}\n' >"$WORK/bad_pace.yaml"
for bad in bad_payload:"asks for 5 kg" bad_pace:"partner\[0\]\.pace"; do
  f=${bad%%:*}
  pat=${bad#*:}
  cocarry-run --scenario "$SCENARIO" --out "$WORK/run" --reuse-demos --no-plots --partner "$WORK/$f.yaml" \
    >"$WORK/$f.txt" 2>&1
  rc=$?
  cat "$WORK/$f.txt"
  [[ $rc -eq 1 ]] || fail "$f: exit $rc, expected 1"
  grep -Eq "$pat" "$WORK/$f.txt" || fail "$f: no message matching '$pat'"
done

# The main job's transport and recorder (tools/run-main.sh); the stock tools on udpm are pipeline.reduced's.
cocarry-run --scenario "$SCENARIO" --out "$WORK/run" --reuse-demos --stage-timeout-s 300 --partner "$SUITE" \
  --lcm-url 'mpudpm://239.255.76.67:7668?ttl=0' --recorder cocarry-logger 2>&1 | tee "$WORK/run.txt"
rc=${PIPESTATUS[0]}
[[ -f "$WORK/run/report.json" ]] || fail "cocarry-run exited $rc and wrote no report.json"
/usr/bin/python3 "$HERE/check_partner.py" "$WORK/run" "$SUITE" || fail "the report's partner section (see above)"
# 0 or 3 (a normal-reproduction target missed is pipeline.reduced's business); 1 means a stage failed.
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "cocarry-run exited $rc"
echo PASS
