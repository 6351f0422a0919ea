#!/usr/bin/env bash
# The test command (README, .ci/run): install what is missing, build, check formatting, run every test with ctest.
# With CI set (any value), it also fails when a test was skipped, or when a test named in tests/expected-tests.txt
# is missing from the build or did not run (tests beyond the list are fine: they are printed, to be added to it).
# Regenerate the list after adding tests: tools/run-tests.sh --update-expected (a full build; it runs no test).
set -euo pipefail
cd "$(dirname "$0")/.."
EXPECTED=$PWD/tests/expected-tests.txt
list_tests() { ctest -N | sed -nE 's/^ *Test +#[0-9]+: (.*)$/\1/p' | sort; }
if [[ "${1:-}" == --update-expected ]]; then
  tools/build.sh
  {
    echo "# Every test the full build must define and run (tools/run-tests.sh with CI set checks it: each name present,"
    echo "# run, not skipped; tests beyond the list are printed). Regenerate: tools/run-tests.sh --update-expected"
    (cd build && list_tests)
  } >"$EXPECTED"
  echo "run-tests: $(grep -vc '^#' "$EXPECTED") test names -> $EXPECTED"
  exit 0
fi
tools/build.sh
tools/check-format.sh
cd build
if [[ -z "${CI:-}" ]]; then
  exec ctest -j"$(nproc 2>/dev/null || echo 2)" --output-on-failure --timeout 600 "$@"
fi
# CI: the whole suite, and the results checked test by test.
rm -f ctest-results.xml
rc=0
ctest -j"$(nproc 2>/dev/null || echo 2)" --output-on-failure --timeout 600 --output-junit ctest-results.xml "$@" || rc=$?
/usr/bin/python3 - "$EXPECTED" ctest-results.xml <<'PY' || rc=1
import sys
import xml.etree.ElementTree as ET
expected = [l.strip() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
cases = {}
for tc in ET.parse(sys.argv[2]).getroot().iter("testcase"):
    if tc.find("skipped") is not None or tc.get("status") in ("notrun", "disabled"):
        state = "skipped"
    elif tc.find("failure") is not None or tc.find("error") is not None or tc.get("status") == "fail":
        state = "failed"
    else:
        state = "passed"
    cases[tc.get("name")] = state
bad = 0
for name in expected:
    if name not in cases:
        print("run-tests (CI): expected test %s is missing (not built, or filtered out)" % name)
        bad += 1
for name, state in sorted(cases.items()):
    if state == "skipped":
        print("run-tests (CI): test %s was SKIPPED: in CI every test must run" % name)
        bad += 1
    elif state == "failed":
        bad += 1
extra = sorted(set(cases) - set(expected))
if extra:
    print("run-tests (CI): %d test(s) beyond tests/expected-tests.txt (fine; add them to it): %s" % (len(extra), ", ".join(extra)))
print("run-tests (CI): %d tests ran, %d expected, %d problem(s)" % (len(cases), len(expected), bad))
sys.exit(1 if bad else 0)
PY
exit $rc
