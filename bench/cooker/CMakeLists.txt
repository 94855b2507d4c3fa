# bench_cooker: timed cooks of four reference parts (see the source's
# header for options). Run from a Release build on an idle machine.
fdem_add_program(bench_cooker SOURCES bench_cooker.cpp DEPS fdem_cooker)
