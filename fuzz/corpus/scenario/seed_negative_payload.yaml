experiment:
  payloads_kg: [-1]
