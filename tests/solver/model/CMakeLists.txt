fdem_add_test(test_model SOURCES test_de_set.cpp test_coupled_model.cpp DEPS fdem_model fdem_remesh)
