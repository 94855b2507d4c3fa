# Adaptive FE → DE substitution (sec. 3, 5): packing replaced elements, field transfer,
# coalescence, compatibility correction.
fdem_add_library(fdem_remesh
  SOURCES region_packing.cpp
  DEPS fdem_cooker fdem_dem fdem_coupling fdem_mesh fdem_util)
