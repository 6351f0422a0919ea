#!/usr/bin/env python3
"""Predicts the wall time of `ctest -jN` from each test's measured time and its scheduling properties.

A model of ctest's scheduler as the suite uses it: at most N tests at once; a test starts when the fixtures it
requires are set up, no running test holds one of its RESOURCE_LOCKs, and neither it nor a running test is
RUN_SERIAL; among the startable tests the costliest starts first. It ignores that tests sharing the machine slow
each other down (the times are those of the run they come from), so it compares scheduling properties, not
machines.

    tools/ctest-schedule-model.py build/ctest-results.xml [--tests TESTS.json] [-j N]

TESTS.json: `ctest -N --show-only=json-v1` in the build directory (made here when not given); the times: the JUnit
file of a full run (tools/run-tests.sh with CI set writes build/ctest-results.xml).
"""
import argparse
import json
import subprocess
import sys
import xml.etree.ElementTree as ET


def load(tests_json, junit):
    times = {tc.get("name"): float(tc.get("time")) for tc in ET.parse(junit).getroot().iter("testcase")}
    tests = []
    for i, x in enumerate(tests_json["tests"]):
        p = {q["name"]: q["value"] for q in x.get("properties", [])}
        tests.append(dict(name=x["name"], idx=i, time=times.get(x["name"], 1.0),
                          locks=set(p.get("RESOURCE_LOCK") or []), serial=bool(p.get("RUN_SERIAL")),
                          setup=set(p.get("FIXTURES_SETUP") or []), req=set(p.get("FIXTURES_REQUIRED") or [])))
    return tests, sum(1 for t in tests if t["name"] not in times)


def simulate(tests, jobs):
    setups = {}
    for t in tests:
        for f in t["setup"]:
            setups.setdefault(f, []).append(t["name"])
    deps = {t["name"]: {s for f in t["req"] for s in setups.get(f, [])} for t in tests}
    by_name = {t["name"]: t for t in tests}
    order = sorted(tests, key=lambda t: -t["time"])
    done, running, pending, now = set(), {}, set(by_name), 0.0
    while pending or running:
        while len(running) < jobs and not any(by_name[r]["serial"] for r in running):
            held = set().union(*(by_name[r]["locks"] for r in running)) if running else set()
            nxt = next((t for t in order if t["name"] in pending and deps[t["name"]] <= done
                        and not (t["serial"] and running) and not (t["locks"] & held)), None)
            if nxt is None:
                break
            running[nxt["name"]] = now + nxt["time"]
            pending.discard(nxt["name"])
        if not running:
            sys.exit("ctest-schedule-model: no test can start (a fixture cycle?): %s" % sorted(pending)[:5])
        name = min(running, key=running.get)
        now = running.pop(name)
        done.add(name)
    return now


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("junit")
    ap.add_argument("--tests", help="ctest -N --show-only=json-v1 output (default: run it in ./build)")
    ap.add_argument("-j", type=int, default=2)
    a = ap.parse_args()
    if a.tests:
        tj = json.load(open(a.tests))
    else:
        tj = json.loads(subprocess.run(["ctest", "-N", "--show-only=json-v1"], cwd="build", check=True,
                                       capture_output=True, text=True).stdout)
    tests, missing = load(tj, a.junit)
    print("tests %d (%d without a measured time: 1 s each), serial sum %.0f s, predicted wall at -j%d: %.0f s"
          % (len(tests), missing, sum(t["time"] for t in tests), a.j, simulate(tests, a.j)))


if __name__ == "__main__":
    main()
