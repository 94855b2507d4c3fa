fdem_add_test(test_io SOURCES test_io.cpp DEPS fdem_io fdem_mesh)
