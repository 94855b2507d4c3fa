# A Charpy V-notch impact test on a tetrahedral (T4) Gmsh mesh: the ISO 148-1 / ASTM E23
# type A bar (55 x 10 x 10 mm: x length, y height, z thickness), a 2 mm deep 45-degree
# V-notch across the thickness in the face y = 0 at mid-length (sharp tip: the standard's
# 0.25 mm root radius is below the DE size), resting on two anvils 40 mm apart on the
# notched face and struck on the opposite face at mid-length at 5.5 m/s (the standard
# pendulum's 5-5.5 m/s). Mesh: ../meshes/charpy_t4.geo, 9,321 linear tetrahedra of 1.5 mm.
# E = 190 GPa, nu = 0.3, rho = 8000 and the failure laws of the Kalthoff cases: beams
# break at an axial strain of 4e-3 (eq. 49), elements are substituted at 3e-3 (eq. 50).
# Expected: the first elements are substituted at the notch tip (6 us), then at the
# anvils (15 us); beams break at the notch tip from ~18 us and the crack runs up the
# ligament towards the striker (500 broken beams at 35 us, near y = 9-10 mm by 60-70 us),
# under which the bar is substituted too: 132 events, the first at 6 us, the last at 64 us,
# 11,417 DEs, 1,370 broken beams, largest energy jump 1.5 %.
# A benchmark of the cost of the events on an unstructured T4 mesh
# (bench/remesh/event_cost.sh, docs/remeshing.md "Event cost by stage"): `solver run
# data/cases/04_charpy_t4.yaml -o out --threads 1` takes 31 s (8,466 steps), of which the
# events 4.5 s; the template 4.8 s (91,995 DEs). Before the event-cost work: 83 s, of which
# the events' stages 25 s (24 s of them factorising the coupling operator).
# DE radius 0.2 mm: a 1.5 mm tetrahedron (0.56 mm^3 median) holds ~9 DEs of the template,
# the smallest over one. At 0.3 mm on a first version of the mesh (0.75 mm at the notch
# tip, ~3 DEs an element) two small tetrahedra held none and could not be
# grown into a packable region: the run stopped at t = 4.5 us.
# Loading: the striker, velocity -5.5 m/s in y on the 2 mm strip 26.5 <= x <= 28.5 mm of
# y = 10 mm; the anvils, y held on the 1 mm strips 7-8 mm and 47-48 mm of y = 0 (both
# ways: no lift-off); x and z free. These strips are the mesh's physical surfaces
# "striker", "anvil_left" and "anvil_right", selected here by boxes because a group
# selects FE nodes only, and the DEs that replace the elements there must be driven too.
title: Charpy V-notch bar, T4 Gmsh mesh, struck at 5.5 m/s
mesh:
  source: file
  file: ../meshes/charpy_t4.msh
material:
  young: 190e9
  poisson: 0.3
  density: 8000
time:
  end_time: 7e-5
  safety: 0.5
de:
  radius_mean: 0.2e-3
  radius_spread: 0.25
  seed: 1
  calibration_cache: ../calibrations.h5
  failure: axial_strain
  failure_threshold: 4e-3
remesh:
  enabled: true
  criterion: max_principal_strain
  threshold: 3e-3
  check_every: 5
  coalescence: extend
boundary_conditions:
  - name: striker
    kind: velocity
    select: box
    box_lo: [0.0265, 0.009999, -1]
    box_hi: [0.0285, 0.010001, 1]
    components: [y]
    function: constant
    value: -5.5
  - name: anvil_left
    kind: fixed
    select: box
    box_lo: [0.007, -1e-6, -1]
    box_hi: [0.008, 1e-6, 1]
    components: [y]
  - name: anvil_right
    kind: fixed
    select: box
    box_lo: [0.047, -1e-6, -1]
    box_hi: [0.048, 1e-6, 1]
    components: [y]
output:
  frames: 35
