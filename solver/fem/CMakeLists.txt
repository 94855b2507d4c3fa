# solver/fem lands with its issue
