# viewer.run_main: two partner behaviours on tests/pipeline/scenario_short.yaml's 3 kg, so that the watched job has
# every kind of plant run the main job has (demonstration, reproduction, partner), and the page probe's window lies
# within the partner runs (~13 s of streaming: run_main.sh).
payloads_kg: [3]
cases:
  - name: impulse_carry
    partner: {kind: impulse, stage: carry, at_s: 8, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}
  - name: stop_carry
    partner: {kind: stop, stage: carry, at_s: 8, duration_s: 2}
