fdem_add_test(test_model SOURCES test_de_set.cpp DEPS fdem_model)
