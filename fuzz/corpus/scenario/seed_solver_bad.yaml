plant:
  solver: magic
