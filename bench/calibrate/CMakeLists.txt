# bench_calibrate: assembly rate, tension-test solve, full calibration (Google Benchmark).
add_executable(bench_calibrate bench_calibrate.cpp)
target_link_libraries(bench_calibrate PRIVATE fdem_calibrate benchmark::benchmark)
fdem_target_warnings(bench_calibrate)
# calibrate_size_study: the size study table of docs/calibration.md.
fdem_add_program(calibrate_size_study SOURCES size_study.cpp DEPS fdem_calibrate)
