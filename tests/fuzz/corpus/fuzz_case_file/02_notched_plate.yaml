# The paper's dynamic remeshing test (sec. 6.2, Figures 19-20): a 3 x 1 x 0.1 m steel
# plate with two edge notches at mid-length, pulled along x. It starts as pure FE;
# elements whose largest principal strain passes 0.008 (eq. 48) are replaced by DEs
# whose beams break at an axial strain of 0.01 (eq. 47). Expected: a first substitution
# at the notches before any beam breaks, later ones as the crack reaches the FE,
# coalescence, and a crack across the centre perpendicular to the load.
#
# Loading: x = 0 held in x (a symmetry plane; y and z free), x = 3 m pulled at 2 m/s
# after a 0.5 ms ramp (a strain rate of ~0.7 /s: about 8 wave transits before the
# paper's first substitution at t = 4.7 ms).
title: notched tensile plate, adaptive FE to DE (paper sec. 6.2), reduced size for CTest
mesh:
  source: notched_plate
  notched_plate:
    length: 3.0
    width: 1.0
    thickness: 0.1
    notch_depth: 0.1
    notch_width: 0.02
    element_size: 0.1
    notch_element_size: 0.1
material:
  young: 200e9
  poisson: 0.3
  density: 8000
time:
  end_time: 0.0125
  safety: 0.5
de:
  radius_mean: 0.015       # reduced: ~2.4x fewer DEs than the full case
  radius_spread: 0.25
  seed: 1
  calibration_cache: ../../calibrations.h5
  failure: axial_strain
  failure_threshold: 0.01
remesh:
  enabled: true
  criterion: max_principal_strain
  threshold: 0.008
  check_every: 10
  coalescence: extend
boundary_conditions:
  - name: hold
    kind: symmetry
    axis: 0
    select: plane
    point: [0, 0, 0]
    normal: [1, 0, 0]
  - name: pull
    kind: velocity
    select: plane
    point: [3, 0, 0]
    normal: [1, 0, 0]
    components: [x]
    function: ramp
    t0: 0
    t1: 0.0005
    v0: 0
    v1: 2.0
output:
  frames: 10
