// A 0.2 x 0.1 x 0.05 m box meshed with 4 x 2 x 2 transfinite linear hexahedra
// (16 elements, 45 nodes), saved as MSH 2.2.
// Regenerate (from this folder): gmsh -3 box_h8_v2.geo -o box_h8_v2.msh
// Physical groups: volume "solid"; surfaces "xmin" ... "zmax"; the z = 0 face
// is left unnamed on purpose so that the reader's "physical_<tag>" naming is
// exercised (it becomes "physical_15").
Point(1) = {0, 0, 0};
Point(2) = {0.2, 0, 0};
Point(3) = {0.2, 0.1, 0};
Point(4) = {0, 0.1, 0};
Line(1) = {1, 2}; // y = 0
Line(2) = {2, 3}; // x = 0.2
Line(3) = {3, 4}; // y = 0.1
Line(4) = {4, 1}; // x = 0
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Transfinite Curve{1, 3} = 5;
Transfinite Curve{2, 4} = 3;
Transfinite Surface{1};
Recombine Surface{1};
// out[0] top surface, out[1] volume, out[2..5] the sides swept from lines 1..4.
out[] = Extrude {0, 0, 0.05} { Surface{1}; Layers{2}; Recombine; };
Physical Volume("solid") = {out[1]};
Physical Surface("ymin") = {out[2]};
Physical Surface("xmax") = {out[3]};
Physical Surface("ymax") = {out[4]};
Physical Surface("xmin") = {out[5]};
Physical Surface("zmax") = {out[0]};
Physical Surface(15) = {1};
Mesh.MshFileVersion = 2.2;
Mesh.Binary = 0;
