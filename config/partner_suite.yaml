# cocarry default partner suite: `cocarry-run --partner default` (or a path to a file like this one) reproduces
# against each case after the normal reproduction of each payload listed here (which must be among the run's
# payloads; empty or absent: the run's first). Loaded by tools/pipeline/partner_suite.hpp; each case's `partner` is
# a scenario partner: block (sim/src/people.hpp PartnerBehaviour; keys kind, stage, at_s, duration_s, pace,
# curvature, regrasp_after_s, force_n, direction, ramp_s, resume_s, jitter_s, seed, timing), validated the same way.
# Times count from the start of the named stage as the partner sees the robot begin it (`timing: auto`, the
# default: in a reproduction the partner follows the robot's lead; the lift is seen when the robot's end of the
# object has risen 1 cm, the carry when it has moved 5 cm, the lowering when it has come 1 cm down; people.seen_*).
# A lead (the partner's own carry) counts from the script's carry start: they begin it on their own clock.
# `timing: script` counts from the script's timetable instead (default scenario: lift 6 s, pause 1.5 s, carry 50 s,
# pause 1.5 s, lower 6 s, each scaled by the reproduction seed's timing variation), which the robot does not follow.
# payloads_kg: [1]         # absent: the run's first payload (1 kg in the default scenario)
cases:
  - name: stop_carry          # the partner stops mid-carry for 3 s, then walks on
    partner: {kind: stop, stage: carry, at_s: 15, duration_s: 3}
  - name: release_carry       # lets go of their end mid-carry (weight share to 0 in 0.1 s), grasps again after 4 s
    partner: {kind: release, stage: carry, at_s: 20, regrasp_after_s: 4}
  - name: impulse_carry       # stumbles: 60 N sideways for 0.3 s
    partner: {kind: impulse, stage: carry, at_s: 25, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}
  - name: push_carry          # pulls backwards with 25 N for 3 s (0.2 s ramps)
    partner: {kind: push, stage: carry, at_s: 10, duration_s: 3, force_n: 25, direction: [-1, 0, 0]}
  - name: lead_fast           # leads the carry at 0.6 of the demonstrations' duration, 5 cm to the left
    partner: {kind: lead, stage: carry, at_s: 0, pace: 0.6, curvature: 0.05}
  - name: stop_lower          # stops 1.5 s into the lowering for 3 s, then lowers on
    partner: {kind: stop, stage: lower, at_s: 1.5, duration_s: 3}
  - name: release_lift        # lets go half-way up the lift (weight share to 0 in 0.1 s), grasps again after 4 s
    partner: {kind: release, stage: lift, at_s: 3, regrasp_after_s: 4}
