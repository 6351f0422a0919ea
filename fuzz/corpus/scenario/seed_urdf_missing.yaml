plant:
  urdf: no_such.urdf
