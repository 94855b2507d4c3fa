fdem_add_library(fdem_mesh
  SOURCES shell.cpp volume_mesh.cpp generators.cpp gmsh_reader.cpp boundary_shell.cpp
  DEPS fdem_geometry fdem_util CGAL::CGAL gmsh::gmsh)
