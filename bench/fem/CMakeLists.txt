# bench_fem: H8 element updates per second per core, 1 and 2 threads, and the
# fraction of the limit of ~2×10⁶ per core (see bench_fem.cpp); the 800-element bar oracle.
add_executable(bench_fem bench_fem.cpp)
target_link_libraries(bench_fem PRIVATE fdem_fem fdem_mesh benchmark::benchmark OpenMP::OpenMP_CXX)
fdem_target_warnings(bench_fem)
