fdem_add_library(fdem_util SOURCES main_guard.cpp DEPS hdf5::hdf5_cpp hdf5::hdf5)
