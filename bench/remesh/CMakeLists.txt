# bench_template_seams: the on-demand packing template's cost and its seams against the
# bulk (docs/remeshing.md, "A template made on demand").
fdem_add_program(bench_template_seams SOURCES template_seams.cpp DEPS fdem_solver_run)
