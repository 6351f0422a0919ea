# The goal set of the pipeline.goals_* tests (with scenario_short.yaml: carry (0.45, -0.675) m in 25 s): four
# demonstrations at the corners of a 0.3 m square about the short scenario's carry end; test goal 1 inside the square
# (not demonstrated); test goal 2 jumps by 30 cm (|(0.26, -0.15)| = 0.300 m) 6 s into the carry, both ends inside.
payload_kg: 3
demonstrate:
  - [0.30, -0.525, 0.0]
  - [0.60, -0.525, 0.0]
  - [0.30, -0.825, 0.0]
  - [0.60, -0.825, 0.0]
test:
  - [0.50, -0.62, 0.0]
  - [0.32, -0.60, 0.0]
jumps: [null, {at_s: 6, to: [0.58, -0.75, 0.0]}]
