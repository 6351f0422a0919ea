#!/usr/bin/python3
"""The checks of faults.sh (one case, from its environment): the robot's own log against the workstation's.
Prints the figures RELIABILITY.md's "Two hosts" table holds, then fails (exit 1) on the first check that does not
hold. Times are wall-clock microseconds (CLOCK_REALTIME: the same clock in every namespace, and the clock of the
loggers' receive times)."""
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lcmlog  # noqa: E402

E = os.environ
CASE, W, LINK = E["CASE"], E["W"], E["LINK"]
T = {k: int(E[k]) for k in ("T_START", "T_END", "T_DOWN", "T_DOWN2", "T_UP", "T_UP2", "T_KILL", "T_RESTART")}
F_PLANT = 1000.0 * float(E["RT_FACTOR"])  # the real-time plant's rate, factor / dt (dt = 1 ms) [Hz]
failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def window(st, t0, t1):
    return [(t, s) for t, s in st if t0 <= t <= t1]


def rate(st):
    """The plant's loop rate from its own sequence numbers (independent of a logger's drops) [Hz]."""
    if len(st) < 2:
        return 0.0
    return (st[-1][1] - st[0][1]) / ((st[-1][0] - st[0][0]) * 1e-6)


robot_counts = lcmlog.channel_counts(W + "/robot.lcmlog")
r_st = lcmlog.states(W + "/robot.lcmlog")
r_ts = lcmlog.task_status(W + "/robot.lcmlog")
w_st = lcmlog.states(W + "/ws.lcmlog")
t0, t1 = T["T_START"] + 1_000_000, T["T_END"] - 500_000  # steady state: 1 s after the robot is up, 0.5 s before stop
print(f"case {CASE}; link: {LINK}")
print(f"robot log: {sum(robot_counts.values())} events, channels {sorted(robot_counts)}")

# --- the robot side, every case
rw = window(r_st, t0, t1)
f_all = rate(rw)
span, got, miss, _, _ = lcmlog.seq_stats(rw)
print(f"robot: loop {f_all:.1f} Hz over {(t1 - t0) * 1e-6:.1f} s; robot's own logger missed {miss} of {span} states")
# A 1 kHz loop on a wall clock: the rate is the plant's as long as it keeps up. 2 % covers the scheduler's stalls on
# this shared 2-core machine (platform notes: rare 2-5 ms spikes, caught up afterwards) and nothing more: a loop
# waiting on the link (20 ms a tick) would be at < 50 Hz.
check(abs(f_all / F_PLANT - 1) <= 0.02, f"robot loop rate {f_all:.1f} Hz within 2 % of {F_PLANT:.0f} Hz")
# From the robot being up to the test stopping it (stopping the plant first makes the controller report it lost,
# after T_END: that is the shutdown, not a fault).
faults = [f for f in lcmlog.faults(W + "/robot.lcmlog") if T["T_START"] <= f[0] <= T["T_END"]]
for f in faults:
    print(f"  FAULT at {(f[0] - T['T_START']) * 1e-6:.3f} s after start: {f[1]} {f[2]} ({f[3]}) active={f[4]}")
if CASE == "model_while_down":
    # With no model yet the controller (--wait-for-models) commands nothing, and the plant's watchdog holds the robot
    # (command_timeout, by design: plant contract) until the models come over the link; that hold is expected here,
    # raised before the link came up and cleared after it. Any other fault is not.
    hold = [f for f in faults if f[1] == "cocarry-plant" and f[2] == "command_timeout"]
    print(f"robot: the plant held the robot (command_timeout) {len([f for f in hold if f[4]])} time(s) while the "
          "controller had no model")
    check(all((f[4] and f[0] < T["T_UP"]) or (not f[4] and f[0] > T["T_UP"]) for f in hold),
          "the plant's hold began while the link was down and ended after it came up")
    faults = [f for f in faults if f not in hold]
# A stall of the robot host itself: the plant publishes a state every tick on its wall clock whatever the link does
# (it reads nothing from the workstation), so consecutive states received by the robot's own logger this far apart
# mean the host did not run its loop (this 2-core VM does that for 15-45 ms a few times a minute, alone on the
# machine: BENCHMARKS.md "Session 16"). A stale-input stop of the controller (20 ms by receipt) or the plant's
# watchdog that begins within such a stall is the host's, not the link's: it is reported, not counted against the
# link. Any other fault, or one outside a stall, still fails.
STALE_S = 0.02 / float(E["RT_FACTOR"])
TIMING = {("cocarry-controller", "stale_wrench"), ("cocarry-controller", "stale_state"),
          ("cocarry-plant", "command_timeout")}
r_sorted = sorted(r_st, key=lambda x: x[1])
stalls = [(a[0], b[0]) for a, b in zip(r_sorted, r_sorted[1:])
          if b[1] == a[1] + 1 and b[0] - a[0] >= 0.75 * STALE_S * 1e6 and T["T_START"] <= b[0] <= T["T_END"]]
print(f"robot host: {len(stalls)} stall(s) of the plant's own loop >= {0.75 * STALE_S * 1e3:.0f} ms while it ran"
      + (" (" + ", ".join(f"{(b - a) * 1e-3:.1f} ms at {(a - T['T_START']) * 1e-6:.2f} s" for a, b in stalls) + ")"
         if stalls else ""))
# ... and of the observer's: its estimates (one per state, on the robot host, nothing from the workstation) received
# by the robot's own logger this far apart while the states were not (the suite's load, 2026-12-25: a 20.1 ms gap in
# WRENCH_ESTIMATE with the states' longest 7.2 ms, and the controller's stale_wrench at its end, 4 s before the link
# went down). A stop within it is the host's too.
r_we = [ts for ts, ch, _ in lcmlog.events(W + "/robot.lcmlog") if ch == "WRENCH_ESTIMATE"]
obs_stalls = [(a, b) for a, b in zip(r_we, r_we[1:])
              if b - a >= 0.75 * STALE_S * 1e6 and T["T_START"] <= b <= T["T_END"]]
print(f"robot host: {len(obs_stalls)} gap(s) of the observer's estimates >= {0.75 * STALE_S * 1e3:.0f} ms while it ran"
      + (" (" + ", ".join(f"{(b - a) * 1e-3:.1f} ms at {(a - T['T_START']) * 1e-6:.2f} s" for a, b in obs_stalls) + ")"
         if obs_stalls else ""))
stalls += obs_stalls


def in_stall(f):
    # Raised during the stall or within 5 ms after its end (the controller sees the silence end as it ends), or
    # cleared after such a raise.
    return any(a <= f[0] <= b + 5000 for a, b in stalls)


host = [f for f in faults if (f[1], f[2]) in TIMING and f[4] and in_stall(f)]
host += [f for f in faults if (f[1], f[2]) in TIMING and not f[4] and
         any(h[1:3] == f[1:3] and h[0] <= f[0] for h in host)]
if host:
    print(f"robot: {len([f for f in host if f[4]])} stale-input stop(s) during the host's own stalls (not the link's): "
          + ", ".join(f"{f[2]} at {(f[0] - T['T_START']) * 1e-6:.3f} s" for f in host if f[4]))
faults = [f for f in faults if f not in host]
check(not faults, f"no FAULT on the robot's bus while it ran, other than the host's stalls ({len(faults)} seen; "
      f"{robot_counts.get('FAULT', 0)} including the shutdown)")
faulted = sum(1 for x in r_ts if x[3] and x[0] <= T["T_END"])
check(len(r_ts) > 0 and faulted == 0, f"the controller never in safe stop ({faulted} of {len(r_ts)} TASK_STATUS faulted)")
if miss / max(span, 1) > 0.001:
    print(f"NOTE: the robot's own logger missed {100 * miss / span:.3f} % (a logger starved of CPU)")
logger_drop = miss / max(span, 1)

# --- the link
if CASE in ("loss_1pct", "loss_10pct"):
    p = 0.01 if CASE == "loss_1pct" else 0.10
    ww = window(w_st, t0, t1)
    span_w, got_w, miss_w, gmax, gaps = lcmlog.seq_stats(ww)
    print(f"workstation: {got_w} of {span_w} states, lost {100 * miss_w / span_w:.3f} % (link {100 * p:.0f} %), "
          f"{len(gaps)} gaps, longest {gmax}")
    # Every message the robot publishes once a tick (STATE, COMMAND, WRENCH_ESTIMATE, FT_SENSOR, GROUND_TRUTH) is one
    # datagram in one frame, lost independently with probability p: the robot's count against the workstation's over
    # the same window (the workstation's shifted by the link's 2 ms) is binomial, sd sqrt(p (1 - p) / n) with
    # n ~ 5 x 2100 (0.1 % at 1 %, 0.3 % at 10 %); 5 sd, plus the window's edges (1 message per channel) and what the
    # same logger missed on the robot (its own drops).
    per_tick = ("STATE", "COMMAND", "WRENCH_ESTIMATE", "FT_SENSOR", "GROUND_TRUTH")
    rc = {c: 0 for c in per_tick}
    wc = {c: 0 for c in per_tick}
    for t, ch, _ in lcmlog.events(W + "/robot.lcmlog"):
        if ch in rc and t0 <= t <= t1:
            rc[ch] += 1
    for t, ch, _ in lcmlog.events(W + "/ws.lcmlog"):
        if ch in wc and t0 + 2000 <= t <= t1 + 2000:
            wc[ch] += 1
    n = sum(rc.values())
    lost = 1 - sum(wc.values()) / n
    tol = 5 * math.sqrt(p * (1 - p) / n) + len(per_tick) / n + logger_drop
    print(f"workstation: {sum(wc.values())} of the robot's {n} per-tick messages, lost {100 * lost:.3f} %")
    check(abs(lost - p) <= tol, f"lost fraction {100 * lost:.3f} % = {100 * p:.0f} % +- {100 * tol:.3f} %")
elif CASE == "delay_20ms":
    # One-way latency from the robot's HEALTH messages (1 Hz from each of its 3 processes): their utime is the wall
    # clock when published, the workstation logger's receive time is after arrival, on the same clock.
    robot_procs = {"cocarry-plant", "cocarry-observer", "cocarry-controller"}
    lat = sorted((t - u) * 1e-3 for t, p, u in lcmlog.health(W + "/ws.lcmlog") if p in robot_procs and t0 <= t <= t1)
    med = statistics.median(lat)
    print(f"workstation: {len(lat)} robot HEALTH messages; one-way latency min {lat[0]:.2f}, median {med:.2f}, "
          f"max {lat[-1]:.2f} ms")
    # The link holds every frame 20 +- 1 ms (uniform) and keeps their order, so nothing arrives in less than 19 ms;
    # the median is 20 ms plus the in-order wait (under 1 ms at these rates) plus the publisher's and the logger's
    # wake-ups (0.1 ms on an idle machine; a real-time logger here): within [19.5, 23] ms.
    check(lat[0] >= 19.0, f"no message faster than the link: min {lat[0]:.2f} ms >= 19 ms")
    check(19.5 <= med <= 23, f"median one-way latency {med:.2f} ms in [19.5, 23] ms")
    at_ws = {s for _, s in w_st}
    crossed = sum(1 for _, s in rw if s in at_ws)
    print(f"workstation: {crossed} of the {len(rw)} states the robot's logger has in the window")
    check(crossed >= 0.999 * len(rw), "every state crossed (no loss on this link; 0.1 % for the logger)")
elif CASE == "link_down":
    t_down = (T["T_DOWN"] + T["T_DOWN2"]) / 2
    t_up = (T["T_UP"] + T["T_UP2"]) / 2
    out = window(r_st, T["T_DOWN"], T["T_UP2"])
    f_out = rate(out)
    before = window(r_st, t0, T["T_DOWN"])
    f_before = rate(before)
    print(f"robot: loop {f_before:.1f} Hz before the outage, {f_out:.1f} Hz during it")
    check(abs(f_out / f_before - 1) <= 0.02, "robot loop rate during the outage within 2 % of the rate before it")
    stages = [x[1] for x in r_ts if T["T_DOWN"] <= x[0] <= T["T_UP2"]]
    versions = {x[2] for x in r_ts if x[0] >= T["T_DOWN"]}
    print(f"robot: reproduction stages during the outage {sorted(set(stages))}, model versions {versions}")
    check(len(stages) > 0 and all(min(v) >= 0 for v in versions),
          "the controller kept reproducing on the models it had")
    # TASK_STATUS comes every 20 states (--status-every): the controller ran through the outage at its full rate.
    n_expect = (T["T_UP2"] - T["T_DOWN"]) * 1e-6 * f_out / 20
    check(len(stages) >= 0.95 * n_expect, f"{len(stages)} TASK_STATUS during the outage (>= 95 % of {n_expect:.0f})")
    span_w, got_w, miss_w, gmax, gaps = lcmlog.seq_stats(w_st)
    dur = (t_up - t_down) * 1e-6
    expect = f_out * dur
    # The gap is the states sent while the link was down: rate x outage. The toggles are timed to < 1 ms (bash's
    # kill between two clock reads); frames inside the link when it went down (up to delay + jitter = 3 ms) are lost
    # with it; the emulator may be descheduled for up to ~20 ms when a toggle comes (this loaded 2-core machine).
    lo, hi = expect - 0.020 * f_out, expect + 0.023 * f_out
    print(f"workstation: outage {dur:.3f} s x {f_out:.1f} Hz = {expect:.0f} states expected; largest gap {gmax} "
          f"(gaps: {len(gaps)}, {miss_w} states missing in all)")
    check(lo <= gmax <= hi, f"the workstation's gap {gmax} states in [{lo:.0f}, {hi:.0f}]")
    check(miss_w - gmax <= 0.001 * span_w + logger_drop * span_w,
          f"apart from the outage, the workstation missed {miss_w - gmax} states (<= 0.1 % + the logger's drops)")
elif CASE == "model_while_down":
    r_models = [t for t, ch, _ in lcmlog.events(W + "/robot.lcmlog") if ch == "GMM_MODEL"]
    first_model = min(r_models) if r_models else None
    with_models = [x[0] for x in r_ts if min(x[2]) >= 0]
    first_use = min(with_models) if with_models else None
    waited = [x for x in r_ts if x[0] < T["T_UP"]]
    print(f"robot: {len(r_models)} GMM_MODEL received, first {((first_model or 0) - T['T_UP']) * 1e-3:.1f} ms after the "
          f"link came up; controller on the models {((first_use or 0) - T['T_UP']) * 1e-3:.1f} ms after it")
    check(first_model is not None and first_model > T["T_UP"], "no model reached the robot while the link was down")
    # --wait-for-models: the controller reports nothing (no TASK_STATUS) until it has a model set.
    check(all(min(x[2]) < 0 for x in waited),
          f"while the link was down the controller ran on no model ({len(waited)} TASK_STATUS before it came up)")
    # The learner re-publishes every 0.5 s: the first copy after the link is up arrives within 0.5 s + the link's
    # 3 ms; the controller takes it on its next state and reports it in its next TASK_STATUS (every 20 states);
    # 5 ms for the loggers' wake-ups.
    status_us = 20 / F_PLANT * 1e6
    check(first_model is not None and first_model - T["T_UP"] <= 0.5e6 + 3e3 + 5e3,
          "the first model arrives within one re-publish period (0.5 s) + 8 ms of the link coming up")
    check(first_use is not None and first_use - T["T_UP"] <= 0.5e6 + 3e3 + status_us + 5e3,
          f"the controller runs on them within 0.5 s + {(3e3 + status_us + 5e3) * 1e-3:.0f} ms of the link coming up")
elif CASE == "workstation_restart":
    versions = {x[2] for x in r_ts if x[0] >= t0}
    print(f"robot: model versions in use {versions}")
    check(len(versions) == 1 and min(next(iter(versions))) >= 0,
          "the controller kept one model set throughout (the restarted learner's re-publish changes nothing)")
    gone = window(r_st, T["T_KILL"], T["T_RESTART"] + 1_000_000)
    print(f"robot: loop {rate(gone):.1f} Hz while the workstation was down and restarting")
    check(abs(rate(gone) / F_PLANT - 1) <= 0.02, f"robot loop rate within 2 % of {F_PLANT:.0f} Hz while the workstation was away")
    w2 = lcmlog.states(W + "/ws2.lcmlog")
    last1 = max((s for _, s in w_st), default=-1)
    first2 = min((s for _, s in w2), default=-1)
    rec = (T["T_END"] - T["T_RESTART"]) * 1e-6
    print(f"workstation: first log ends at seq {last1}; the restarted logger's starts at {first2}, {len(w2)} states "
          f"in {rec:.1f} s")
    check(first2 > last1 >= 0, "the restarted workstation records the robot's states from where they are now")
    # It records from its start (within 1 s of the restart: process start-up) to the stop: at least (rec - 1 s) x rate.
    check(len(w2) >= (rec - 1.0) * F_PLANT * 0.98, "the restarted logger records the robot at its full rate")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
