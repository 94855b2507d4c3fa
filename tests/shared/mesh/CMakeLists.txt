fdem_add_test(test_shell SOURCES test_shell.cpp DEPS fdem_mesh)
fdem_add_test(test_volume_mesh SOURCES test_volume_mesh.cpp DEPS fdem_mesh)
fdem_add_test(test_generator_guards SOURCES test_generator_guards.cpp DEPS fdem_mesh)
