# The goal set of the pipeline.goals_* tests (with scenario_short.yaml: carry (0.45, -0.675) m in 25 s): four
# demonstrations at the corners of a 0.2 m square about the short scenario's carry end, one test goal inside.
payload_kg: 3
demonstrate:
  - [0.35, -0.575, 0.0]
  - [0.55, -0.575, 0.0]
  - [0.35, -0.775, 0.0]
  - [0.55, -0.775, 0.0]
test:
  - [0.50, -0.62, 0.0]
