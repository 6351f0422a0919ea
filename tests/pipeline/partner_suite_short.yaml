# pipeline.partner: two behaviours on tests/pipeline/scenario_short.yaml's 3 kg (lift 6 s, pause 1 s, carry 25 s).
payloads_kg: [3]
cases:
  - name: release_lift
    partner: {kind: release, stage: lift, at_s: 3, regrasp_after_s: 2}
  - name: impulse_carry
    partner: {kind: impulse, stage: carry, at_s: 8, duration_s: 0.3, force_n: 60, direction: [0, 1, 0]}
