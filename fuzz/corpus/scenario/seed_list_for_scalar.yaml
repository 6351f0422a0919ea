plant:
  dt: [1, 2]
