// Seed 002's fibre-wound extending actuator (002_30acb035d2981bdb.txt, section II): the
// elastomer body as a structured mesh of 20-node hexahedra, for CalculiX. Open it in gmsh to
// look at it; fem_driver.py runs `gmsh -3 actuator.geo -setnumber sides 4 ...` per case.
// Units: mm. Each parameter below keeps its value unless given with -setnumber.
//
// The section: a regular polygon channel of `sides` sides (0: a circle) and area `area`, inside
// a circle of radius R_c + wall (R_c the polygon's circumradius), so the wall is `wall` at its
// thinnest point, the polygon's corners (docs/MODEL.md, "circumscribed", the tube model's
// default reading). The body: a bottom cap of thickness `cap` (the fixed end), the channel of
// length `length`, a top cap of thickness `cap` (the free end). The ring between channel and
// outer circle is cut into one four-sided patch per polygon side (six for the circle) and
// meshed transfinite, so the outer surface is a regular grid in angle and height (the fibre
// is tied to it); the channel's cross-section inside the caps is meshed with quadrangles.
// `element_size` sets the size around and through the wall, `axial_size` (0: the same) the
// size along the axis, which resolves the wall bulging between the fibre's turns
// (docs/FEM.md, mesh study).
// Three stacked extrusions give hexahedra; the middle stage of the channel's own section is
// meshed but left out of the physical body: it is the cavity.
If (!Exists(sides))
  sides = 0;
EndIf
If (!Exists(area))
  area = 132.665;
EndIf
If (!Exists(wall))
  wall = 5;
EndIf
If (!Exists(length))
  length = 100;
EndIf
If (!Exists(cap))
  cap = 5;
EndIf
If (!Exists(element_size))
  element_size = 8;
EndIf
h = element_size;
If (!Exists(axial_size))
  axial_size = 0;
EndIf
ha = (axial_size > 0) ? axial_size : h;
SetFactory("Built-in");
nseg = (sides == 0) ? 6 : sides;
If (sides == 0)
  rc = Sqrt(area / Pi);
Else
  rc = Sqrt(2 * area / (sides * Sin(2 * Pi / sides)));
EndIf
b = rc + wall;
// Nodes per patch edge around (odd, so that the cap's quadrangles close: Blossom needs an
// even number of boundary segments) and through the wall (at least two elements).
nt = 2 * Ceil(2 * Pi * b / nseg / h / 2) + 1;
nr = Ceil(wall / h) + 1;
If (nr < 3)
  nr = 3;
EndIf
ncap = Ceil(cap / h);
nlen = Ceil(length / ha);
c = newp; Point(c) = {0, 0, 0};
For k In {0 : nseg - 1}
  phi = 2 * Pi * k / nseg;
  pin[k] = newp; Point(pin[k]) = {rc * Cos(phi), rc * Sin(phi), 0};
  pout[k] = newp; Point(pout[k]) = {b * Cos(phi), b * Sin(phi), 0};
EndFor
For k In {0 : nseg - 1}
  k1 = (k + 1) % nseg;
  If (sides == 0)
    side[k] = newl; Circle(side[k]) = {pin[k], c, pin[k1]};
  Else
    side[k] = newl; Line(side[k]) = {pin[k], pin[k1]};
  EndIf
  arc[k] = newl; Circle(arc[k]) = {pout[k], c, pout[k1]};
  rad[k] = newl; Line(rad[k]) = {pin[k], pout[k]};
EndFor
For k In {0 : nseg - 1}
  k1 = (k + 1) % nseg;
  Transfinite Curve{side[k], arc[k]} = nt;
  Transfinite Curve{rad[k]} = nr;
  ll = newll; Curve Loop(ll) = {side[k], rad[k1], -arc[k], -rad[k]};
  ring[k] = news; Plane Surface(ring[k]) = {ll};
  Transfinite Surface{ring[k]};
  Recombine Surface{ring[k]};
EndFor
cl = newll; Curve Loop(cl) = {side[]};
core = news; Plane Surface(core) = {cl};
Recombine Surface{core};
For k In {0 : nseg - 1}
  e[] = Extrude {0, 0, cap} { Surface{ring[k]}; Layers{ncap}; Recombine; };
  vb[k] = e[1];
  e2[] = Extrude {0, 0, length} { Surface{e[0]}; Layers{nlen}; Recombine; };
  vm[k] = e2[1];
  e3[] = Extrude {0, 0, cap} { Surface{e2[0]}; Layers{ncap}; Recombine; };
  vt[k] = e3[1];
EndFor
e[] = Extrude {0, 0, cap} { Surface{core}; Layers{ncap}; Recombine; };
cb = e[1];
e2[] = Extrude {0, 0, length} { Surface{e[0]}; Layers{nlen}; Recombine; };
e3[] = Extrude {0, 0, cap} { Surface{e2[0]}; Layers{ncap}; Recombine; };
ct = e3[1];
Physical Volume("body") = {vb[], vm[], vt[], cb, ct};
Mesh.ElementOrder = 2;
Mesh.SecondOrderIncomplete = 1;  // 20-node hexahedra (serendipity), as Abaqus' C3D20
Mesh.RecombineAll = 1;
Mesh.Algorithm = 6;
