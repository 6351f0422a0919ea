plant:
  gravity: .inf
