# pipeline.goals_limits's goal set: goals_short.yaml's demonstrations (reused from pipeline.goals_lockstep's run,
# the corners of a 0.3 m square about (0.45, -0.675) m, placing surface at the start height) and the goals at the
# edges of what the robot does (docs/goals.md "Limits"):
#  1. 30 % of the square's size (0.09 m) beyond it in x: measured and reported (check_goals.py --measured-only 1);
#  2. a placing surface 8 cm above the start height, inside the square (3-D placing within 5 cm);
#  3. one 8 cm below, whose marker is hidden for 7 s 6 s into the carry (the goal-lost rules: stale at 1 s, lost
#     and held at 5 s, resumed when seen again);
#  4. beyond the base's travel (|(3.2, -1.0)| = 3.35 m > --goal-max-travel-m 3 m): refused, nothing moves;
#  5. a placing surface 15 cm above (beyond --goal-max-height-offset-m 0.1 m): refused, nothing moves.
payload_kg: 3
demonstrate:
  - [0.30, -0.525, 0.0]
  - [0.60, -0.525, 0.0]
  - [0.30, -0.825, 0.0]
  - [0.60, -0.825, 0.0]
test:
  - [0.69, -0.70, 0.0]
  - [0.45, -0.70, 0.08]
  - [0.40, -0.72, -0.08]
  - [3.20, -1.00, 0.0]
  - [0.45, -0.675, 0.15]
hides: [null, null, {at_s: 6, for_s: 7}]
