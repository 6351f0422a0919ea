#!/usr/bin/env bash
# Runs one namespace test: tools/netns/cocarry-netns --fresh -- CMD... (see CocarryNetnsTest.cmake).
# cocarry-netns exits 77 when it cannot make the namespace (not root, unshare or ip missing). That is a FAILURE
# (exit 1, saying why): a test that cannot run has not passed. Only a user who chose so skips them:
# COCARRY_ALLOW_NO_NETNS=1 turns it into ctest's skip (77), and never when CI is set (tools/run-tests.sh then also
# fails on any skipped test).
#   netns-test.sh COCARRY_NETNS_SCRIPT CMD [ARGS...]
NETNS=${1:?usage: netns-test.sh COCARRY_NETNS CMD...}
shift
"$NETNS" --fresh -- "$@"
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
