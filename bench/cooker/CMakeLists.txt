# bench_cooker lands with its issue
