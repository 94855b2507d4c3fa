# Adaptive FE → DE substitution (sec. 3, 5): packing replaced elements, field transfer,
# coalescence, compatibility correction.
fdem_add_library(fdem_remesh
  SOURCES region_packing.cpp field_transfer.cpp substitution.cpp de_interpolation.cpp
          packing_template.cpp
          compatibility_correction.cpp
  DEPS fdem_cooker fdem_dem fdem_beam fdem_coupling fdem_fem fdem_mesh fdem_util Boost::headers
       CGAL::CGAL)
