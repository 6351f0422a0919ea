# pipeline.goals_realtime's goal set: goals_short.yaml's demonstrations (reused from pipeline.goals_lockstep's run)
# and only its second test goal, the one whose marker jumps by 30 cm 6 s into the carry: the steady undemonstrated
# goal is pipeline.goals_lockstep's, and real time pays every reproduction and reference demonstration at wall-clock
# pace (the suite's time budget).
payload_kg: 3
demonstrate:
  - [0.30, -0.525, 0.0]
  - [0.60, -0.525, 0.0]
  - [0.30, -0.825, 0.0]
  - [0.60, -0.825, 0.0]
test:
  - [0.32, -0.60, 0.0]
jumps: [{at_s: 6, to: [0.58, -0.75, 0.0]}]
