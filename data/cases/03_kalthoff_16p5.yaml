# The Kalthoff-Winkler experiment (sec. 6.3, Table 4): the half plate (100 x 100 x 9 mm
# in the frame of the mesh generator: notch along x from the impacted edge x = 0, tip at
# x = 50 mm, y = 25 mm; symmetry plane y = 0), struck at 16.5 m/s on 0 <= y < 24.5 mm of
# the edge x = 0. E = 190 GPa, nu = 0.3, rho = 8000 (maraging steel 18Ni1900). Beams break
# at an axial strain of 4e-3 (eq. 49), elements are substituted at 3e-3 (eq. 50).
# Expected: a crack from the notch tip at about 70 degrees to the notch (experiment ~70,
# paper 66), not before the dilatational wave reaches the tip (~10 us), running below
# the Rayleigh speed (~2.8 km/s).
# DE radius 0.5 mm, finer than the 10 m/s case's 0.75 mm: the 1 mm notch slot is then one
# DE wide, and the fully DEM plate cracks from the tip at ~70 degrees (at 0.75 mm it only
# shows a damage zone at the tip; docs/remeshing.md).
title: Kalthoff-Winkler half plate, impact 16.5 m/s (the common benchmark velocity)
mesh:
  source: kalthoff
  kalthoff:
    element_size: 0.005
    notch_element_size: 0.0025
    layers: 2
material:
  young: 190e9
  poisson: 0.3
  density: 8000
time:
  end_time: 9e-5
  safety: 0.5
de:
  radius_mean: 0.5e-3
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
  - name: symmetry
    kind: symmetry
    axis: 1
    select: plane
    point: [0, 0, 0]
    normal: [0, 1, 0]
  - name: impact
    kind: velocity
    select: box
    box_lo: [-1e-6, -1e-6, -1]
    box_hi: [1e-6, 0.0245, 1]
    components: [x]
    function: constant
    value: 16.5
output:
  frames: 30
