plant:
  dt: .nan
