fdem_add_test(test_config SOURCES test_config.cpp DEPS fdem_config)
