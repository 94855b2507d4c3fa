fdem_add_library(fdem_io
  SOURCES h5.cpp h5_heap_check.cpp atomic_file.cpp packing.cpp calibration_cache.cpp calibration_recipes.cpp xdmf.cpp
  DEPS fdem_geometry fdem_util hdf5::hdf5_cpp hdf5::hdf5)
