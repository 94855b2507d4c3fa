# Adaptive FE → DE substitution (sec. 3, 5) as stages: criterion and selection, filler
# (packing template or cooker), transfer, junction, correction, and the remesher that runs
# them (docs/architecture.md).
fdem_add_library(fdem_remesh
  SOURCES substitution.cpp event_plan.cpp region_packing.cpp packing_template.cpp filler.cpp
          field_transfer.cpp de_interpolation.cpp transfer.cpp junction.cpp
          compatibility_correction.cpp correction.cpp remesher.cpp
  DEPS fdem_model fdem_cooker fdem_dem fdem_beam fdem_coupling fdem_fem fdem_mesh fdem_util
       Boost::headers CGAL::CGAL OpenMP::OpenMP_CXX)
