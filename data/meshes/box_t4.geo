// A 0.2 x 0.1 x 0.05 m box meshed with linear tetrahedra, saved as MSH 4.1.
// Regenerate (from this folder): gmsh -3 box_t4.geo -o box_t4.msh
// Physical groups: volume "solid"; one surface group per bounding face, named
// like the generators' node groups ("xmin" ... "zmax").
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 0.2, 0.1, 0.05};
Mesh.MeshSizeMin = 0.025;
Mesh.MeshSizeMax = 0.025;
Mesh.ElementOrder = 1;
Mesh.MshFileVersion = 4.1;
Mesh.Binary = 0;
// OpenCASCADE numbers the faces of a box x-, x+, y-, y+, z-, z+.
Physical Volume("solid") = {1};
Physical Surface("xmin") = {1};
Physical Surface("xmax") = {2};
Physical Surface("ymin") = {3};
Physical Surface("ymax") = {4};
Physical Surface("zmin") = {5};
Physical Surface("zmax") = {6};
