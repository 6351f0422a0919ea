plant:
  q_init_deg: [0, 0, 0]
