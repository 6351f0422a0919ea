# pipeline.goals_limits's goal set: goals_short.yaml's demonstrations (reused from pipeline.goals_lockstep's run,
# the corners of a 0.3 m square about (0.45, -0.675) m, placing surface at the start height) and the goals at the
# edges of what the robot does (docs/goals.md "Limits"):
# (a goal 30 % beyond the demonstrated region is measured by the main job's generalisation run, config/goals_main.yaml
# goal 2, and reported there: not asserted, so not repeated here for the suite's time)
#  1. a placing surface 8 cm above the start height, inside the square (3-D placing within 5 cm);
#  2. one 8 cm below, whose marker is hidden for 7 s 6 s into the carry (the goal-lost rules: stale at 1 s, lost
#     and held at 5 s, resumed when seen again);
#  3. beyond the base's travel (|(3.1, -0.5)| = 3.14 m > --goal-max-travel-m 3 m; the marker 3.77 m from the platform,
#     inside the camera's 4 m range): refused, nothing moves;
#  4. a placing surface 15 cm above (beyond --goal-max-height-offset-m 0.1 m): refused, nothing moves;
#  5. a marker beyond the camera's 4 m range of the platform (about 4.4 m; also beyond the travel): never seen, so
#     never judged; the robot waits at the start gate and nothing moves;
#  6. a goal behind the modelled obstacle (centre 0.52 m from the flange's start, halfway along the straight carry,
#     radius 0.15 m; 0.5 m from goals 1 and 2's carries): refused, nothing moves.
payload_kg: 3
demonstrate:
  - [0.30, -0.525, 0.0]
  - [0.60, -0.525, 0.0]
  - [0.30, -0.825, 0.0]
  - [0.60, -0.825, 0.0]
test:
  - [0.45, -0.70, 0.08]
  - [0.40, -0.72, -0.08]
  - [3.10, -0.50, 0.0]
  - [0.45, -0.675, 0.15]
  - [3.80, -0.50, 0.0]
  - [1.00, 0.30, 0.0]
obstacles:
  - [0.50, 0.15, 0.15]
hides: [null, {at_s: 6, for_s: 7}]
