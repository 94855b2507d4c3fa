# bench_fem lands with its issue
