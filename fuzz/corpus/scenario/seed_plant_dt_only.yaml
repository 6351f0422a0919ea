plant:
  dt: 0.002
