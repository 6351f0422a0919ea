# The main job's generalisation run (tools/run-main.sh --goals; docs/goals.md "Main job"): the smallest goal set that
# still measures issue 13's figures at one payload. Four demonstrations at the corners of a 0.4 m square around the
# paper's (0.9, -1.35) m (the TP carry's start and goal frames need the goals to vary in both directions), then
#  1. a goal inside the square, not demonstrated, on a placing surface 5 cm above the start height (placing error
#     3-D, velocity MAE against a reference demonstration, beside the single-frame GMR and the demonstration mean);
#  2. a goal 30 % of the square (0.12 m) beyond it in x (measured and reported);
#  3. a goal beyond the base's travel (|(3.2, -0.6)| = 3.26 m > 3 m) but within the camera's 4 m range of the
#     platform (the marker is 3.89 m away: the goal is offset from the flange, 0.64 m ahead of the platform):
#     refused before the task begins, 3 s observed;
#  4. a goal whose marker stands beyond the camera's 4 m range of the platform (about 4.4 m): never seen, so
#     neither judged nor refused; the robot waits at the start gate and nothing moves (3 s observed).
# The goal jump, the goal lost and the placing surface below the start are pipeline.goals_* tests (short scenario).
# config/goals_default.yaml is the fuller set (five demonstrations, four test goals and a jump).
payload_kg: 3
demonstrate:
  - [0.70, -1.15, 0.00]
  - [1.10, -1.15, 0.00]
  - [0.70, -1.55, 0.00]
  - [1.10, -1.55, 0.00]
test:
  - [1.00, -1.25, 0.05]
  - [1.22, -1.35, 0.00]
  - [3.20, -0.60, 0.00]
  - [3.80, -0.60, 0.00]
