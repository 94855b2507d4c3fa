# solver/dem lands with its issue
