fdem_add_library(fdem_config SOURCES parameters.cpp cli.cpp DEPS fdem_util yaml-cpp)
