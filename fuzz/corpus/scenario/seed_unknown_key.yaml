plant:
  dtt: 0.001
