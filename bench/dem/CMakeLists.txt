# bench_dem: beam updates per second per core on a 10⁵-sphere block, 1 and 2 threads,
# and contact checks per second.
add_executable(bench_dem bench_dem.cpp)
target_link_libraries(bench_dem PRIVATE fdem_dem benchmark::benchmark OpenMP::OpenMP_CXX)
fdem_target_warnings(bench_dem)
