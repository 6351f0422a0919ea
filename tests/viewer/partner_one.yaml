# viewer.run_main: one partner behaviour on tests/pipeline/scenario_short.yaml's 3 kg, so that the watched job has
# every kind of plant run the main job has (demonstration, reproduction, partner).
payloads_kg: [3]
cases:
  - name: impulse_carry
    partner: {kind: impulse, stage: carry, at_s: 8, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}
