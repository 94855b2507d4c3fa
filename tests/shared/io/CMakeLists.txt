fdem_add_test(test_io
  SOURCES test_io.cpp test_packing_io.cpp test_calibration_cache.cpp test_xdmf.cpp
  DEPS fdem_io fdem_mesh)
