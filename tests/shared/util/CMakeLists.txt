fdem_add_test(test_util SOURCES test_util.cpp DEPS fdem_util)
