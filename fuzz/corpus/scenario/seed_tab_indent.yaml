plant:
	dt: 0.001
