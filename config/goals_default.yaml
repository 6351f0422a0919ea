# cocarry-run --goals default: carrying to goals seen at run time (docs/goals.md, issue 13). Loaded and validated by
# tools/pipeline/goal_set.cpp: unknown keys and bad values are errors naming the key.
# A goal is [dx, dy, dz] [m]: the carry's displacement from the flange's start (as script.carry_dx, carry_dy) and the
# placing surface's height about the start height (script.place_dz, within +-0.1 m for a demonstration).
payload_kg: 3
# Five demonstrations spread over a 0.4 m square around the paper's (0.9, -1.35) m, placing heights -5..+5 cm.
demonstrate:
  - [0.70, -1.15, 0.00]
  - [1.10, -1.15, 0.05]
  - [0.70, -1.55, -0.05]
  - [1.10, -1.55, 0.00]
  - [0.90, -1.35, 0.03]
# Goals not demonstrated: two inside the region, one 30 % (0.12 m) beyond it in x, one the robot must refuse
# (beyond the base's travel, --goal-max-travel-m 3 m).
test:
  - [1.00, -1.25, 0.00]
  - [0.80, -1.45, 0.00]
  - [1.22, -1.35, 0.00]
  - [3.00, -2.00, 0.00]
# Optional, one entry per test goal (null: none): the marker jumps during the carry.
jumps: [null, {at_s: 15, to: [0.80, -1.17, 0.00]}]
