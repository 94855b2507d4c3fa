fdem_add_library(fdem_solver_common SOURCES time_function.cpp DEPS fdem_util)
