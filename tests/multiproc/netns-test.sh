#!/usr/bin/env bash
# Runs one namespace test: tools/netns/cocarry-netns --fresh -- CMD... (see CocarryNetnsTest.cmake).
# cocarry-netns exits 77 when it cannot make the namespace (not root, unshare or ip missing). That is a FAILURE
# (exit 1, saying why): a test that cannot run has not passed. Only a user who chose so skips them:
# COCARRY_ALLOW_NO_NETNS=1 turns it into ctest's skip (77), and never when CI is set (tools/run-tests.sh then also
# fails on any skipped test).
#   netns-test.sh COCARRY_NETNS_SCRIPT CMD [ARGS...]
# COCARRY_TEST_SCHED (set by CocarryNetnsTest.cmake): idle runs the test at SCHED_IDLE (a lockstep test: it takes
# only the cycles nothing else wants), other at SCHED_OTHER (a real-time test, whatever class ctest runs in).
NETNS=${1:?usage: netns-test.sh COCARRY_NETNS CMD...}
shift
sched=()
case ${COCARRY_TEST_SCHED:-} in
  idle) sched=(chrt --idle 0) ;;
  other) sched=(chrt --other 0) ;;
  "") ;;
  *) echo "FAIL: COCARRY_TEST_SCHED=$COCARRY_TEST_SCHED: idle, other or unset" >&2; exit 1 ;;
esac
if [[ ${#sched[@]} -gt 0 ]] && ! "${sched[@]}" true 2>/dev/null; then
  echo "FAIL: cannot run at ${sched[*]} (SCHED_IDLE to SCHED_OTHER needs CAP_SYS_NICE: run the tests as root)" >&2
  exit 1
fi
"${sched[@]}" "$NETNS" --fresh -- "$@"
rc=$?
if [[ $rc -eq 77 ]]; then
  if [[ "${COCARRY_ALLOW_NO_NETNS:-}" == 1 && -z "${CI:-}" ]]; then
    echo "SKIPPED (COCARRY_ALLOW_NO_NETNS=1): no private network namespace could be made here" >&2
    exit 77
  fi
  echo "FAIL: no private network namespace could be made (cocarry-netns exit 77: needs root, unshare and ip)." >&2
  echo "      To skip the namespace tests on purpose set COCARRY_ALLOW_NO_NETNS=1 (ignored when CI is set)." >&2
  exit 1
fi
exit $rc
