// Charpy V-notch specimen (ISO 148-1 / ASTM E23 type A): a 55 x 10 x 10 mm bar
// (x length, y height, z thickness), a 2 mm deep 45-degree V-notch across the
// whole thickness in the face y = 0 at mid-length x = 27.5 mm, with a sharp
// tip (the standard's 0.25 mm root radius is below the DE size, so it is left
// out). Linear tetrahedra, saved as MSH 4.1.
// Regenerate (from this folder): gmsh -3 charpy_t4.geo -o charpy_t4.msh
// Physical groups: volume "solid"; surfaces "xmin" ... "zmax" for the bounding
// faces ("ymin" is the notched face without the notch and the anvil patches),
// "notch" (its two flanks), "striker" (the 2 mm strip of y = 10 mm under the
// striker, 26.5 <= x <= 28.5 mm) and "anvil_left" / "anvil_right" (the 1 mm
// strips of y = 0 on the supports, 7 <= x <= 8 mm and 47 <= x <= 48 mm: a
// 40 mm span).
// Element size 1.5 mm throughout: 9,321 tetrahedra, 2,314 nodes (gmsh 4.8.4).
SetFactory("OpenCASCADE");
L = 0.055; W = 0.010; B = 0.010;  // bar: x, y, z
xn = 0.0275; an = 0.002;          // notch: centre x, depth
hn = an * Tan(22.5 * Pi / 180);   // half opening of the notch at y = 0
hs = 0.001; xs = L / 2;           // striker strip: half width, centre
ha = 0.0005; xa = 0.0075;         // anvil strips: half width, centre from each end
size = 0.0015;                    // element size

Box(1) = {0, 0, 0, L, W, B};
// The notch cutter: a triangle prism, extended 1 mm past the bar's faces.
e = 0.001;
Point(101) = {xn - hn * (an + e) / an, -e, -e};
Point(102) = {xn + hn * (an + e) / an, -e, -e};
Point(103) = {xn, an, -e};
Line(101) = {101, 102};
Line(102) = {102, 103};
Line(103) = {103, 101};
Curve Loop(101) = {101, 102, 103};
Plane Surface(101) = {101};
cut[] = Extrude {0, 0, B + 2 * e} { Surface{101}; };
bar[] = BooleanDifference{ Volume{1}; Delete; }{ Volume{cut[1]}; Delete; };
// The striker and anvil strips, imprinted on the faces y = W and y = 0.
Rectangle(201) = {xs - hs, W, 0, 2 * hs, B};
Rotate {{1, 0, 0}, {xs - hs, W, 0}, Pi / 2} { Surface{201}; }
Rectangle(202) = {xa - ha, 0, 0, 2 * ha, B};
Rotate {{1, 0, 0}, {xa - ha, 0, 0}, Pi / 2} { Surface{202}; }
Rectangle(203) = {L - xa - ha, 0, 0, 2 * ha, B};
Rotate {{1, 0, 0}, {L - xa - ha, 0, 0}, Pi / 2} { Surface{203}; }
bar[] = BooleanFragments{ Volume{bar[0]}; Delete; }{ Surface{201, 202, 203}; Delete; };

Mesh.MeshSizeMin = size;
Mesh.MeshSizeMax = size;
Mesh.ElementOrder = 1;
Mesh.MshFileVersion = 4.1;
Mesh.Binary = 0;

d = 1e-6;
Physical Volume("solid") = {bar[0]};
Physical Surface("xmin") = Surface In BoundingBox {-d, -d, -d, d, W + d, B + d};
Physical Surface("xmax") = Surface In BoundingBox {L - d, -d, -d, L + d, W + d, B + d};
Physical Surface("zmin") = Surface In BoundingBox {-d, -d, -d, L + d, W + d, d};
Physical Surface("zmax") = Surface In BoundingBox {-d, -d, B - d, L + d, W + d, B + d};
str[] = Surface In BoundingBox {xs - hs - d, W - d, -d, xs + hs + d, W + d, B + d};
top[] = Surface In BoundingBox {-d, W - d, -d, L + d, W + d, B + d};
top[] -= {str[]};
anl[] = Surface In BoundingBox {xa - ha - d, -d, -d, xa + ha + d, d, B + d};
anr[] = Surface In BoundingBox {L - xa - ha - d, -d, -d, L - xa + ha + d, d, B + d};
bot[] = Surface In BoundingBox {-d, -d, -d, L + d, d, B + d};
bot[] -= {anl[], anr[]};
notch[] = Surface In BoundingBox {xn - hn - d, -d, -d, xn + hn + d, an + d, B + d};
notch[] -= {bot[]};
Physical Surface("ymin") = {bot[]};
Physical Surface("ymax") = {top[]};
Physical Surface("notch") = {notch[]};
Physical Surface("striker") = {str[]};
Physical Surface("anvil_left") = {anl[]};
Physical Surface("anvil_right") = {anr[]};
// Expected: ymin 4 pieces, ymax 2, notch 2, striker 1, each anvil 1.
Printf("surfaces: ymin %g, ymax %g, notch %g, striker %g, anvils %g %g", #bot[], #top[],
       #notch[], #str[], #anl[], #anr[]);
