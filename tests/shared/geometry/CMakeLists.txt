fdem_add_test(test_geometry SOURCES test_types.cpp DEPS fdem_geometry)
