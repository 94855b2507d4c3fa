# solver/common lands with its issue
