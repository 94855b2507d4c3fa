# bench_dem lands with its issue
