object:
  length: heavy
